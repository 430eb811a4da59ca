# `make demo`: the whole pipeline on a small budget (about 13 minutes on a 2-core CPU): a small
# dataset, a short FCRNO2 `cpu` training, a short D3QNI2 training of configuration #2, then the
# test protocol for that policy, random, bump_turn and oracle. Finished stages are reused.
out: outputs/demo
dataset:
  frames: 1500
  width: 160
  height: 128
  train_world: train
  test_world: test
  val_fraction: 0.1
  test_fraction: 0.1
  trajectory_steps: 40
  every: 2
  random_layouts: 0.5
  seed: 0
fcrno2:                      # overrides of recipes/config/train_fcrno2.yaml
  optim: {epochs: 4, lr: 5.0e-4}
  logger: {backend: wandb}
d3qn:                        # overrides of recipes/config/train_d3qn.yaml
  experiment: table1_2
  episodes: 60
  eval: {every: 30}
  checkpoint: {every: 30}
evaluate:
  world: test
  runs: 3
  max_steps: 2000            # short: a run still short of all dirt here "did not finish"

defaults:
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
