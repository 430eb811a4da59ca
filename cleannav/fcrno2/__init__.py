"""Stage 2, FCRNO2 (Sections III-C, IV-A, IV-C): its dataset, losses, metrics, training, and loading a trained one."""
