# D3QNI2 training (paper Sections III-G, IV-D); defaults for what the paper leaves open are Xie et
# al.'s. Pick a Table I row with experiment=table1_2 ... table1_8, swap a component by name, then
# override anything:
#   python recipes/train_d3qn.py experiment=table1_2 reward.k_a=-2
#   python recipes/train_d3qn.py reward=drive replay=uniform target=hard perception=ground_truth
defaults:
  - train_d3qn_schema
  - perception: fcrno2          # fcrno2 (perception.checkpoint=...) or ground_truth
  - reward: paper               # paper (k_c, k_f, k_a) or drive
  - model: d3qni2               # d3qni2, dirt_only (#8) or depth_only (Xie's D3QN)
  - replay: prioritized         # prioritized or uniform
  - target: soft                # soft (tau) or hard (interval)
  - _self_
  - experiment: null
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

world: train                    # a shipped world name or a path to any world file
image: {width: 160, height: 128}   # the camera, and what perception hands the Q-network
layout: {kind: static, warmup: 100, every: 5, n_min: 15, n_max: 25, curriculum: 0}   # random (dirt layouts), procedural (rooms),
                                #   apartments or mixed (rooms and apartments): the world for the run's first `warmup`
                                #   episodes (ceil(warmup / workers) per env worker), then a new one every `every`
                                #   episodes; curriculum > 0: generated rooms grow from their family's smallest side
                                #   to its largest over that many episodes after the warm-up
episodes: 800
max_frames: null                # also stop after this many env steps (null: no cap)
max_minutes: null               # also stop (with a checkpoint) after this much wall time; resume=true goes on
budget_minutes: null            # also stop once the run's training minutes over all its starts (its history's) reach
                                #   this; a resume of a run past it trains no more
random_episodes: 10             # the paper: the first 10 episodes act randomly
learn_after_episodes: 0         # gradient steps start once the buffer holds a batch and this many episodes ran
max_episode_steps: 500
bump: end                       # end: a training episode ends on its first contact (the paper); continue: -10 a
                                #   contact step and the episode goes on, so the robot learns to leave a wall
contact: stop                   # a contact step leaves the robot at its last free position (stop) or slides it
                                #   along the surface (slide); with bump=end only the episode's last frame differs
reflex: none                    # turn: the bumper turn (a random 45-180 degrees, as bump_turn's) drives after each
                                #   press and the replay stores its actions; evaluate such a robot with 'reflexes=[turn]'
random_starts: 0.0              # share of training episodes that start from a random free pose, not the world's start
stuck: {steps: 0, distance: 1.0}   # steps > 0: a training episode that stays within distance m of one point for
                                #   steps steps with no dirt visited ends with the -10 of a bump (0: never, the paper)
gamma: 0.99
coverage: 0.0                   # reward per m² of floor the robot's own map newly explores on a step (Active Neural
                                #   SLAM's coverage reward); needs the `map` view; training only
n_steps: 1                      # n-step returns (DQfD's n = 10): the frame-store replay sums up to n rewards of
                                #   the episode ahead and bootstraps from the state after them with gamma ** n
optim:
  lr: 1.0e-4
  batch_size: 8
  updates_per_batch: 1          # gradient steps per collected batch
  mirror: false                 # see each sampled transition left-right mirrored with probability 1/2 (pictures
                                #   flipped, turns swapped: the base, camera and reward are symmetric)
collector:
  frames_per_batch: 1           # Xie: one gradient step per env step
  workers: 1                    # env workers (ParallelEnv processes, or remote collectors); frames_per_batch a multiple
  backend: local                # local; async (the collector in its own process, collecting while the learner
                                #   learns); or ray (TorchRL's RayCollector; pip install -e '.[distributed]')
  weight_update_interval: 1     # ray: batches between sending the policy's weights to the remote collectors
  sub_threads: 1                # async: torch threads of the collector's process (its FCRNO2)
ray:
  address: null                 # null: start a local Ray; auto or host:port: join a running cluster
  num_cpus: null                # a local Ray's CPUs (null: every core)
  memory_gb: 2                  # memory each remote collector reserves
exploration: {eps_init: 0.1, eps_end: 0.0001, annealing_steps: 20000}
loss: {function: l2}
demonstrations: {teacher: none, episodes: 0, share: 0.0, margin: 0.8, weight: 1.0, td_weight: 1.0, pretrain: 0,
                 label: taught}
                                #   DQfD (Hester et al. 2018): the teacher (seeker_explore: dirt_seeker
                                #   reflex=explore; seeker_plan: dirt_seeker reflex=plan; view_seeker: a function of
                                #   the map, bumper and motion views, which the network must see) drives the
                                #   `episodes` after the random ones and a `share` of the later ones, its steps
                                #   marked in the replay; the large-margin loss (l = margin, times weight) on them
                                #   joins the TD loss
                                #   (times td_weight; 0: imitation alone, no RL);
                                #   `pretrain` updates on the replay when its own episodes end, before the network
                                #   drives (DQfD's pre-training); `label: every` also marks the network's steps with
                                #   the teacher's choice (DAgger). A training aid: no evaluation runs it
eval:
  every: 50                     # a greedy episode with its route map and video every N episodes (0: never)
checkpoint:
  every: 50
  replay: false                 # also save the replay buffer (large) for an exact resume
  keep: 0                       # keep a copy of the checkpoint every N episodes under out/snapshots (0: none)
logger: {backend: wandb, mode: offline, project: cleannav, name: d3qni2}
device: auto
threads: null                   # torch CPU threads (null: one per core)
seed: 0
out: runs/d3qn
init_from: null                 # a trained robot (checkpoint or policy file) whose Q-network starts this run:
                                #   fine-tuning, e.g. bump=continue from a bump=end robot; optimizer, replay, counters anew
resume: false

hydra:
  run:
    dir: .
  sweep:                                     # -m: one parent folder, a folder per job named by its swept values
    dir: runs/sweeps/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${folder_name:${hydra.sweep.dir},${hydra.overrides.task}}
  output_subdir: null
