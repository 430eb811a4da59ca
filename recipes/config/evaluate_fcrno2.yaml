# A trained FCRNO2 on splits of a collected dataset (the dirt "loss" column is BCE, whatever it was trained with).
defaults:
  - evaluate_fcrno2_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

checkpoint: runs/fcrno2/checkpoint.pt   # an FCRNO2 checkpoint or a policy file (its FCRNO2)
data: data/fcrn                         # a dataset made by recipes/collect_dataset.py
splits: [test]
precision: auto                         # as perception runs it (bf16 where native); fp32 for the exact arithmetic
dirt_threshold: 0.1                     # as train_fcrno2.yaml's loss.dirt_threshold
out: null                               # a JSON file for the metrics (null: print only)

hydra:
  run:
    dir: .
  output_subdir: null
