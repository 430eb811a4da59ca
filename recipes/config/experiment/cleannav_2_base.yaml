# @package _global_
# CleanNav's configuration #2, stage 1 of 2: Table I #2 (static layout, k_c 2, k_f +1, k_a -1, views depth and
# dirt, the paper's bump=end) with the training settings that made it learn on every seed (README, "Learning a
# robot that frees itself"): half the episodes from a random free start, a soft target of tau 0.005 (one update
# of 32 per 16 frames leaves tau 0.001's target about 16,000 frames behind), 8 env workers, 400 episodes.
# Stage 2, experiment=cleannav_2, fine-tunes the robot this writes.
defaults:
  - override /reward: paper
  - override /model: d3qni2
bump: end
layout: {kind: static}
reward: {k_c: 2.0, k_f: 1.0, k_a: -1}
random_starts: 0.5
episodes: 400
collector: {frames_per_batch: 16, workers: 8}
optim: {batch_size: 32}
target: {tau: 0.005}
eval: {every: 100}
checkpoint: {every: 25}
logger: {name: cleannav_2_base}
out: runs/cleannav_2_base
