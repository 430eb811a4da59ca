# The paper's test protocol (Table II). Override anything, e.g.
#   python recipes/evaluate.py world=envs/worlds/test.yaml 'policies=[random,oracle,runs/table1_2/checkpoint.pt]'
world: test                           # a shipped world name or the path of any world file
policies: [random, bump_turn, oracle] # names, or paths of trained D3QNI2 checkpoints (.pt)
runs: 3
max_steps: 100000                     # a run still short of all dirt here "did not finish"
seed: 0
out: outputs/evaluate
logger: {backend: none, mode: offline, project: cleannav, name: evaluate}   # wandb or csv to log it too

defaults:
  - evaluate_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
