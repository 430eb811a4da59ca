# Xie et al.'s obstacle-avoidance reward alone: Eq. 5 and the collision penalty, no dirt terms.
defaults:
  - drive_schema
name: drive
collision: -10.0
