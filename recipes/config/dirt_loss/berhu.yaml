# The paper's choice: the same berHu loss as depth, on a clamped intensity head.
defaults:
  - dirt_loss_schema
name: berhu
