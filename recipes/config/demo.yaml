# `make demo`: the whole pipeline on a small budget: a small dataset, a short FCRNO2 `cpu` training, a
# short D3QNI2 training of configuration #2, then the test protocol for that policy, random, bump_turn
# and oracle. Each block holds overrides of its stage's recipe YAML (add another with +, e.g.
# +dataset.width=304); finished stages are reused.
defaults:
  - demo_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

out: outputs/demo
dataset: {frames: 1500}                    # recipes/config/collect_dataset.yaml
fcrno2:                                    # recipes/config/train_fcrno2.yaml
  optim: {epochs: 4, lr: 5.0e-4}
  logger: {backend: wandb}
d3qn:                                      # recipes/config/train_d3qn.yaml
  experiment: table1_2
  episodes: 60
  eval: {every: 30}
  checkpoint: {every: 30}
evaluate:                                  # recipes/config/evaluate.yaml
  world: test
  runs: 3
  max_steps: 2000            # short: a run still short of all dirt here "did not finish"

hydra:
  run:
    dir: .
  output_subdir: null
