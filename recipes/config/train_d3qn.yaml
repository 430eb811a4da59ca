# D3QNI2 training (paper Sections III-G, IV-D); defaults for what the paper leaves open are Xie et
# al.'s. Pick a Table I row with experiment=table1_2 ... table1_8, then override anything:
#   python recipes/train_d3qn.py experiment=table1_2 reward.k_a=-2
defaults:
  - _self_
  - experiment: null
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

world: train                    # a shipped world name or a path to any world file
perception: fcrno2              # fcrno2 (the paper) or ground_truth (the env's depth/dirt truth)
fcrno2_checkpoint: runs/fcrno2_cpu_L2/checkpoint.pt
image: {width: 160, height: 128}   # 304 x 228 for the paper FCRNO2 preset
layout: {kind: static, warmup: 100, every: 5, n_min: 15, n_max: 25}
reward: {name: paper, k_c: 2.0, k_f: 1.0, k_a: -1.0}
model:
  views: [depth, dirt]          # [dirt] is configuration #8, [depth] Xie's D3QN
  head: dueling
episodes: 800
max_frames: null                # also stop after this many env steps (null: no cap)
max_minutes: null               # also stop (with a checkpoint) after this much wall time; resume=true goes on
random_episodes: 10             # the paper: the first 10 episodes act randomly
learn_after_episodes: 0         # gradient steps start once the buffer holds a batch and this many episodes ran
max_episode_steps: 500
gamma: 0.99
optim:
  lr: 1.0e-4
  batch_size: 8
  updates_per_batch: 1          # gradient steps per collected batch
collector:
  frames_per_batch: 1           # Xie: one gradient step per env step
replay:
  capacity: 25000               # the paper's replay memory
  alpha: 0.6
  beta: 0.4
  storage: memmap               # memmap (uint8 stacks on disk under out/replay) or memory
exploration: {eps_init: 0.1, eps_end: 0.0001, annealing_steps: 20000}
target: {kind: soft, tau: 0.001, hard_interval: 1000}
loss: {function: l2}
eval:
  every: 50                     # a greedy episode with its route map and video every N episodes (0: never)
checkpoint:
  every: 50
  replay: false                 # also save the replay buffer (large) for an exact resume
logger: {backend: wandb, mode: offline, project: cleannav, name: d3qni2}
device: auto
seed: 0
out: runs/d3qn
resume: false

hydra:
  run:
    dir: .
  output_subdir: null
