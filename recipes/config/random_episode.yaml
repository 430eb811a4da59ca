# One random-action episode in evaluation mode (bumps counted, the episode goes on).
# Override anything: python recipes/random_episode.py world=train max_steps=10000 seed=3
world: test            # a shipped world name or a path to any world file
max_steps: 5000        # the episode stops here if dirt is still left
seed: 0
out: outputs/random_episode

defaults:
  - random_episode_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
