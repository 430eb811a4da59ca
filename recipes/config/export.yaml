# A trained robot as one self-contained policy file (D3QNI2 and FCRNO2 weights, config, format version,
# training summary; no optimizer, target network or replay), for evaluate.py, the demo and other machines:
#   python recipes/export.py run=~/cleannav-runs/table1_2_w8_s0 out=pretrained/table1_2.pt
defaults:
  - export_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

run: runs/table1_2           # a D3QNI2 training folder (its checkpoint.pt) or checkpoint file
out: outputs/export/policy.pt # the policy file to write (.pt)
encoding: fp16               # fp32, fp16, or int8 (the two 8,320 x 512 dueling layers as int8, the rest fp16;
                             #   smaller, but it lost the shipped robot's test-world result: pretrained/README.md)

hydra:
  run:
    dir: .
  output_subdir: null
