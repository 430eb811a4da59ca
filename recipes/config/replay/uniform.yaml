# Uniform replay, as the paper and Xie et al. had.
defaults:
  - uniform_schema
name: uniform
capacity: 25000
storage: memmap
store: frames         # frames: each frame once, re-stacked at sampling; stacks: both stacks per transition
