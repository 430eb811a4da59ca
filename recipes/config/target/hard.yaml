# Hard target updates: a copy of the online network every `interval` updates.
defaults:
  - hard_schema
name: hard
interval: 1000
