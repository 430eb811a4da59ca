# A half-width ResNet-18 FCRN that trains on a 2-core machine: 160 x 128 RGB in, 160 x 128 out.
defaults:
  - fcrn_schema
preset: cpu
L: 2                  # task-specific blocks; the paper tried 1, 2, 3, 10
tasks: [depth, dirt]  # [depth] or [dirt] for the single-task networks
input_size: null      # (H, W) the RGB is resized to; null: the preset's
