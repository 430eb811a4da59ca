# The paper's FCRNO2 ablation (Section IV-C, Figure 9): L = 1, 2, 3, 10 and the single-task networks,
# trained on the same data. `train` overrides recipes/config/train_fcrno2.yaml for every variant, e.g.
#   python recipes/ablate_fcrno2.py data=data/fcrn train.optim.epochs=5 '~variants.L10'
data: data/fcrn
out: runs/ablate_fcrno2
variants:                    # name: its own overrides of recipes/config/train_fcrno2.yaml
  L1: {fcrn: {L: 1}}
  L2: {fcrn: {L: 2}}
  L3: {fcrn: {L: 3}}
  L10: {fcrn: {L: 10}}
  depth_only: {fcrn: {tasks: [depth]}}
  dirt_only: {fcrn: {tasks: [dirt]}}
train:
  optim: {epochs: 150}
  time_limit_min: null

defaults:
  - ablate_fcrno2_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
