# Focal loss (Lin et al. 2017) on logits: down-weights the many easy background pixels.
defaults:
  - focal_schema
name: focal
gamma: 2.0
alpha: 0.25
