"""Networks: FCRNO2 (perception) and D3QNI2 (navigation) live here."""
