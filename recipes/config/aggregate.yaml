# A sweep's runs per configuration, seeds pooled; each job is evaluated by the paper's protocol once. E.g.
#   python recipes/train_d3qn.py -m experiment=table1_2,table1_8 seed=0,1,2 hydra.sweep.dir=runs/sweeps/seeds
#   python recipes/aggregate.py sweep=runs/sweeps/seeds
defaults:
  - aggregate_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

sweep: runs/sweeps/seeds   # the multirun's folder (hydra.sweep.dir): one job folder per run
out: null              # null: <sweep>/aggregate
world: test            # each job's robot is evaluated here
runs: 3
max_steps: 10000
seed: 0
stuck_steps: 300       # the evaluation's stuck rule (recipes/config/evaluate.yaml)
stuck_distance: 1.0
contact: stop          # the env's contact model (recipes/config/evaluate.yaml)
window: 50             # episodes in the reward curves' moving mean
allow_missing: false   # true: aggregate the jobs that hold a checkpoint, the table naming those that do not

hydra:
  run:
    dir: .
  output_subdir: null
