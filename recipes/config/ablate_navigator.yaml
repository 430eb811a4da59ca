# The learned navigator's ablation: experiment=navigator, then each of its ingredients removed in turn, every
# variant trained to the same budget of training minutes, exported with `eyes` as its FCRNO2 and evaluated alone
# (reflexes=[none]: every action its network's) on one suite beside the oracle, e.g.
#   python recipes/ablate_navigator.py out=~/cleannav-runs/ablate_navigator budget_minutes=60 evaluate.runs=1
#   python recipes/ablate_navigator.py '~variants.no_warm_start' evaluate.suite=apartments
out: runs/ablate_navigator       # <variant>/ (its training run), robots/<variant>.pt, suite/ (the evaluation),
                                 #   table.md; a stopped ablation resumes: a trained variant is not trained again
budget_minutes: 180              # training minutes of each variant, summed over its starts (a resumed one trains
                                 #   what is left of it)
eyes: pretrained/generalist.pt   # the FCRNO2 every exported variant perceives with (they train on ground truth)
variants:                        # name: its own overrides of train_d3qn.yaml with experiment=navigator
  navigator: {}
  no_map: {model: {views: [depth, dirt, motion]}}
  no_motion: {model: {views: [depth, dirt, map]}}
  one_step: {n_steps: 1}
  no_teacher: {demonstrations: {teacher: none, episodes: 0, share: 0.0, pretrain: 0}}
  no_pretraining: {demonstrations: {pretrain: 0}}
  taught_labels: {demonstrations: {label: taught}}
  no_margin: {demonstrations: {weight: 0.0}}
  no_td: {demonstrations: {td_weight: 0.0}}        # imitation alone: DAgger on the margin loss, no RL
  margin_weight_1: {demonstrations: {weight: 1.0}}
  relu_head: {model: {head: dueling}}
  l2_loss: {loss: {function: l2}}
  slow_lr: {optim: {lr: 1.0e-4}}
  no_mirror: {optim: {mirror: false}}
  no_curriculum: {layout: {curriculum: 0}}
  rooms_only: {layout: {kind: procedural}}
  no_random_starts: {random_starts: 0.0}
  no_warm_start: {init_from: null}
train: {}                        # overrides of train_d3qn.yaml for every variant, after the navigator preset
                                 #   (+train.seed=1 +train.collector.workers=4)
evaluate:                        # overrides of recipes/config/evaluate.yaml (policies: the variants' robots)
  suite: unseen
  reflexes: [none]
  runs: 1
  contact: slide
  max_steps: 10000
  workers: 2
  progress_bars: false

defaults:
  - ablate_navigator_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
