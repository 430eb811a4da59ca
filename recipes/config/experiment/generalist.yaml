# @package _global_
# A generalist robot for rooms it has never seen: configuration #2's views and reward, a new procedural room
# (envs.procedural, seeds below 1,000,000) every 5 episodes, and the training settings that made #2 learn in
# the test world (README, "Learning a robot that frees itself"): half the episodes from a random free start,
# a soft target of tau 0.005 for one update of 32 per 16 frames, 8 env workers, and the stuck rule in training
# from the start (100 steps within 1 m without dirt end an episode with -10: cleannav_2's stage 2, whose seed-1
# robot finished 18 of the unseen suite's 63 runs, the stage-1 robots of seeds 0 and 2 4 and 1). 1,500
# episodes: the rooms vary, so it sees each kind of room less often than #2 sees its one room (a choice, not yet
# measured).
defaults:
  - override /reward: paper
  - override /model: d3qni2
bump: end
layout: {kind: procedural, warmup: 0, every: 5}
random_starts: 0.5
stuck: {steps: 100}
reward: {k_c: 2.0, k_f: 1.0, k_a: -1}
episodes: 1500
collector: {frames_per_batch: 16, workers: 8}
optim: {batch_size: 32}
target: {tau: 0.005}
logger: {name: generalist}
out: runs/generalist
