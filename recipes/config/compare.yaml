# Two rows of finished suites, paired run for run (the same rooms and seeds). E.g.
#   python recipes/evaluate.py suite=unseen 'policies=[pretrained/generalist.pt,dirt_seeker]' 'reflexes=[explore]' out=outputs/unseen
#   python recipes/compare.py suite=outputs/unseen a='generalist reflex=explore' b='dirt_seeker reflex=explore'
defaults:
  - compare_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

suite: outputs/evaluate       # a finished suite's folder (recipes/evaluate.py suite=...), or its digest
                              #   (results/digests/suites/<name>.json, which keeps each run): row a's
a: generalist reflex=explore  # a row of its summary.md
b: dirt_seeker reflex=explore # a row of b_suite's
b_suite: null                 # null: the same suite; else another suite of the same rooms and seeds
out: null                     # null: <suite>/compare (a digest needs one)

hydra:
  run:
    dir: .
  output_subdir: null
