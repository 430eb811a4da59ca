# A training run's learning curve: each snapshot it kept (train with checkpoint.keep=N) evaluated as the network
# alone (no reflexes) on the validation suite, training-seed rooms of both families, beside the oracle. E.g.
#   python recipes/learning_curve.py run=~/cleannav-runs/navigator/s0 out=results/navigator_curve
defaults:
  - learning_curve_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

run: runs/navigator                   # a training folder with snapshots/checkpoint_<episodes>.pt
out: outputs/learning_curve           # episode_<n>/ (a suite folder per snapshot: a stopped curve resumes),
                                      #   curve.json, curve.png, reward.png
validation: {rooms: 3, first_seed: 990000}   # 3 procedural rooms and 3 apartments of training seeds
runs: 1
max_steps: 3000
seed: 0
stuck_steps: 300                      # as the evaluations: 300 steps within 1 m with no dirt visited end a run
stuck_distance: 1.0
contact: slide
workers: 1                            # processes running whole runs side by side

hydra:
  run:
    dir: .
  output_subdir: null
