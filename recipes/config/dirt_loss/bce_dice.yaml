# BCE plus Dice: per-pixel calibration and overlap together.
defaults:
  - dirt_loss_schema
name: bce_dice
