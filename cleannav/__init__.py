"""The glue: transforms, training and evaluation loops, reports."""
