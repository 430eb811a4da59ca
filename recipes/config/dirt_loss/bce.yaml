# Binary cross-entropy on logits.
defaults:
  - dirt_loss_schema
name: bce
