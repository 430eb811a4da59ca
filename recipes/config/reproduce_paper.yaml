# The paper end to end: collect 10,000 frames, train FCRNO2 (L = 2), train every Table I
# configuration (#2-#8) for 800 episodes, evaluate them and the random robot (#1) in the test world,
# and write the table beside the paper's. Each block holds overrides of its stage's recipe YAML (add
# another with +, e.g. +d3qn.seed=1); finished stages are reused, stopped ones resume.
#   python recipes/reproduce_paper.py                       # everything
#   python recipes/reproduce_paper.py 'experiments=[table1_2,table1_8]' fcrno2.optim.epochs=20
defaults:
  - reproduce_paper_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

out: runs/paper
dataset: {frames: 10000}                   # recipes/config/collect_dataset.yaml
fcrno2:                                    # recipes/config/train_fcrno2.yaml
  fcrn: {preset: cpu, L: 2}
  optim: {epochs: 150}
experiments: [table1_2, table1_3, table1_4, table1_5, table1_6, table1_7, table1_8]
d3qn:                                      # recipes/config/train_d3qn.yaml, for every experiment
  episodes: 800
  collector: {frames_per_batch: 16}   # one update of 32 per 16 frames (workers: 1 until 8 are shown to learn as well)
  optim: {batch_size: 32}             # (Xie's 1 update of 8 per frame runs at about 10 env steps/s)
evaluate:                                  # recipes/config/evaluate.yaml
  world: test
  runs: 3
  max_steps: 100000

hydra:
  run:
    dir: .
  output_subdir: null
