# A trained robot as one self-contained policy file (D3QNI2 and FCRNO2 weights, config, format version,
# training summary; no optimizer, target network or replay), for evaluate.py, the demo and other machines:
#   python recipes/export.py run=~/cleannav-runs/table1_2_w8_s0 out=pretrained/table1_2.pt
#   python recipes/export.py run=~/cleannav-runs/navigator/s0 out=pretrained/navigator.pt eyes=pretrained/generalist.pt
defaults:
  - export_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

run: runs/table1_2           # a D3QNI2 training folder (its checkpoint.pt), its checkpoint, or a policy file
out: outputs/export/policy.pt # the policy file to write (.pt)
encoding: compact            # fp32, fp16, compact (fp16 with the dueling head's value stream as int8: the value
                             #   adds the same to every action's Q, so the greedy actions are fp16's), or int8
                             #   (both 8,320 x 512 dueling layers as int8; it lost the shipped robot's result)
eyes: null                   # an FCRNO2 checkpoint or policy file the robot perceives with in place of its own,
                             #   e.g. pretrained/generalist.pt for a robot trained on ground-truth views

hydra:
  run:
    dir: .
  output_subdir: null
