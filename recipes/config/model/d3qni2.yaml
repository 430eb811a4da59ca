# D3QNI2 (CleanNav): one CNN for the depth stack, one for the cropped dirt stack, a dueling head.
defaults:
  - qnet_schema
views: [depth, dirt]
head: dueling
