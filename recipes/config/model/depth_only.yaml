# Xie et al.'s D3QN: the depth view alone.
defaults:
  - qnet_schema
views: [depth]
head: dueling
