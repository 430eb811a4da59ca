# The paper end to end: collect 10,000 frames, train FCRNO2 (L = 2), train every Table I
# configuration (#2-#8) for 800 episodes, evaluate them and the random robot (#1) in the test world,
# and write the table beside the paper's. Finished stages are reused, stopped ones resume.
#   python recipes/reproduce_paper.py                       # everything
#   python recipes/reproduce_paper.py 'experiments=[table1_2,table1_8]' fcrno2.optim.epochs=20
out: runs/paper
dataset:
  frames: 10000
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
  model: {preset: cpu, L: 2}
  optim: {epochs: 150}
experiments: [table1_2, table1_3, table1_4, table1_5, table1_6, table1_7, table1_8]
d3qn:                        # overrides of recipes/config/train_d3qn.yaml, for every experiment
  episodes: 800
  collector: {frames_per_batch: 16}   # one update of 32 per 16 frames: #2 trained in 79.5 min here
  optim: {batch_size: 32}             # (Xie's 1 update of 8 per frame runs at about 10 env steps/s)
evaluate:
  world: test
  runs: 3
  max_steps: 100000

defaults:
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
