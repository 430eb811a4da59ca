# FCRNO2 dataset collection (paper Section IV-A); the one place its settings are written (the demo
# and the paper reproduction override some of them). Override anything, e.g.
#   python recipes/collect_dataset.py frames=500 out=data/small
defaults:
  - collect_dataset_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

frames: 10000          # total over the three splits
width: 160             # the camera's RGB: 160 x 128 for the cpu FCRNO2, 304 x 228 for the paper's
height: 128
label_width: 160       # depth and dirt truth: 160 x 128, both FCRNO2 presets' output (Laina et al.)
label_height: 128
train_world: train     # train and val frames: this world, its own layout and random layouts
test_world: test       # test frames: this world, or unseen (the unseen suite's first unseen_rooms rooms, in turn)
unseen_rooms: 20
val_fraction: 0.1
test_fraction: 0.1
trajectory_steps: 40   # steps per trajectory, each from a random free pose
every: 2               # keep every 2nd frame of a trajectory
random_layouts: 0.5    # share of trajectories with a random dirt layout
procedural_rooms: 0.0  # share of train and val trajectories in a new procedural training room (seeds < 1,000,000)
seed: 0
out: data/fcrn
progress: true

hydra:
  run:
    dir: .
  output_subdir: null
