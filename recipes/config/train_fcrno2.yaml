# FCRNO2 training (paper Sections III-D, IV-C). Swap a component by name, override anything, e.g.
#   python recipes/train_fcrno2.py data=data/fcrn fcrn=paper fcrn.L=3 dirt_loss=berhu optim.epochs=5
defaults:
  - train_fcrno2_schema
  - fcrn: cpu                 # cpu (half-width ResNet-18, 160 x 128 in) or paper (ResNet-50, 304 x 228 in)
  - dirt_loss: bce_dice       # berhu (the paper: the same loss as depth), bce, focal, dice, bce_dice
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

data: data/fcrn               # a dataset made by recipes/collect_dataset.py
loss:
  depth_weight: 1.0
  dirt_weight: 1.0
  dirt_threshold: 0.1         # a truth pixel is dirt when the with/without-dirt difference exceeds this
optim:
  lr: 5.0e-5                  # the paper's Adam learning rate
  batch_size: 16
  epochs: 150                 # the paper's; cap wall time with time_limit_min
  precision: fp32             # fp32, or bf16 autocast for the forward and losses (fp32 weights and Adam)
augment:
  hflip: true
time_limit_min: null          # stop after the epoch that crosses this many minutes
log_images: 4                 # validation samples pictured each epoch
data_in_ram: true             # read the train split into RAM as stored (uint8 RGB) rather than from its memmap
device: auto                  # auto = cuda when present, else cpu
threads: null                 # torch CPU threads (null: one per core)
seed: 0
out: runs/fcrno2
resume: false
logger:
  backend: wandb              # wandb (offline unless mode=online), csv, none
  mode: offline
  project: cleannav
  name: fcrno2

hydra:
  run:
    dir: .
  sweep:                                     # -m: one parent folder, a folder per job named by its swept values
    dir: runs/sweeps/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${folder_name:${hydra.sweep.dir},${hydra.overrides.task}}
  output_subdir: null
