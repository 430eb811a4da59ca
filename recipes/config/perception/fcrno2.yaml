# The paper's pipeline: a trained FCRNO2 turns each RGB frame into depth and dirt.
defaults:
  - fcrno2_schema
name: fcrno2
checkpoint: runs/fcrno2_cpu_L2/checkpoint.pt
precision: bf16               # bf16 autocast inference (x2 at batch 8, test accuracy within 0.001 of fp32) or fp32
