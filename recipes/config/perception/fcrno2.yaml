# The paper's pipeline: a trained FCRNO2 turns each RGB frame into depth and dirt.
defaults:
  - fcrno2_schema
name: fcrno2
checkpoint: runs/fcrno2_cpu_L2/checkpoint.pt
precision: auto               # auto: bf16 autocast where the CPU (AVX512-BF16, AMX) or GPU runs it natively (x2 at
                              #   batch 8 there, test accuracy within 0.001 of fp32), else fp32; or fp32, bf16
