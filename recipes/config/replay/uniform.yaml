# Uniform replay, as the paper and Xie et al. had.
defaults:
  - uniform_schema
name: uniform
capacity: 25000
storage: memmap
