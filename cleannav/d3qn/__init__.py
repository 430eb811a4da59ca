"""Stage 4, D3QNI2 (Sections III-E to III-G, IV-D): the recipe factories, the training loop, and a trained robot on
disk."""
