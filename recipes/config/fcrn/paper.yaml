# Laina et al.'s ResNet-50 FCRN as the paper: 304 x 228 RGB in, 160 x 128 depth and dirt out.
defaults:
  - fcrn_schema
preset: paper
L: 2
tasks: [depth, dirt]
input_size: null      # (H, W) the RGB is resized to; null: the preset's
