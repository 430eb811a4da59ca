"""Stage 6, the report: route maps, charts, colourings, episode videos and Markdown tables."""
