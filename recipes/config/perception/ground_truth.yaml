# The simulator's depth and dirt truth through the same preparation, crop and stacks (privileged).
defaults:
  - ground_truth_schema
name: ground_truth
