# The paper's pipeline: a trained FCRNO2 turns each RGB frame into depth and dirt.
defaults:
  - fcrno2_schema
name: fcrno2
checkpoint: runs/fcrno2_cpu_L2/checkpoint.pt
