# Soft target updates (Xie et al.): target <- tau online + (1 - tau) target after every update.
defaults:
  - soft_schema
name: soft
tau: 0.001
