# Soft Dice on sigmoid probabilities, over the batch.
defaults:
  - dirt_loss_schema
name: dice
