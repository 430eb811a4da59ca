# FCRNO2 training (paper Sections III-D, IV-C). Override anything, e.g.
#   python recipes/train_fcrno2.py data=data/fcrn model.L=3 loss.dirt=berhu optim.epochs=5
data: data/fcrn               # a dataset made by recipes/collect_dataset.py
model:
  preset: cpu                 # cpu (half-width ResNet-18, 160 x 128 in) or paper (ResNet-50, 304 x 228 in)
  L: 2                        # task-specific blocks; the paper tried 1, 2, 3, 10
  tasks: [depth, dirt]        # [depth] or [dirt] for the single-task networks
loss:
  dirt: bce_dice              # berhu (the paper: the same loss as depth), bce, focal, dice, bce_dice
  depth_weight: 1.0
  dirt_weight: 1.0
  dirt_threshold: 0.1         # a truth pixel is dirt when the with/without-dirt difference exceeds this
optim:
  lr: 5.0e-5                  # the paper's Adam learning rate
  batch_size: 16
  epochs: 150                 # the paper's; cap wall time with time_limit_min
augment:
  hflip: true
time_limit_min: null          # stop after the epoch that crosses this many minutes
log_images: 4                 # validation samples pictured each epoch
device: auto                  # auto = cuda when present, else cpu
seed: 0
out: runs/fcrno2
resume: false
logger:
  backend: wandb              # wandb (offline unless mode=online), csv, none
  mode: offline
  project: cleannav
  name: fcrno2

defaults:
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
