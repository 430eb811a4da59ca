# @package _global_
# The learned navigator (issue "the network, not scripted code, cleans rooms it has never seen"): the network reads
# a map of its own beside its camera views and is evaluated alone (`reflexes=[none]`).
# - views: depth and dirt, `map`, an egocentric crop of the map it builds from them and its odometry (obstacles,
#   seen floor, remembered dirt, its trail, frontiers), and `motion`, its wheel command (which of the 7 actions are
#   in force: the teacher's pure pursuit chooses by it); in training the simulator's depth and dirt truth
#   (`perception=ground_truth`, 3.2x the frames a second of FCRNO2's views with 8 workers on 2 cores); exported
#   with the generalist's FCRNO2 as its eyes (`recipes/export.py eyes=pretrained/generalist.pt`), it is evaluated on
#   what its camera and FCRNO2 see, the gap measured by `perceptions=[own,ground_truth]`;
# - its Q-network starts from the generalist's (`init_from`; the map and motion views' inputs at zero weight) with
#   leaky ReLUs in the dueling head (`model.head=dueling_leaky`, the same parameters): under ReLUs the advantage
#   stream's units go dormant within 20-40 episodes of this training (Sokar et al. 2023; `bench/q_spread.py`),
#   every action then about the same value and the greedy choice no longer the teacher's;
# - DQfD with DAgger's labels: the scripted `dirt_seeker reflex=explore` teaches the first 40 episodes (5 a worker)
#   and a quarter of the later ones, and rides along in the others, labelling each step the network drives with its
#   own choice (`label: every`); 2,000 updates on its episodes alone before the network drives (DQfD's
#   pre-training), then the large-margin loss on every labelled step, weighted 10 (it keeps the actions apart
#   where the TD loss alone lets them collapse), beside a 10-step TD loss (DQfD's n), Huber
#   (`smooth_l1`) so that the TD term's gradient, whose targets reach -100 where the robot scrapes a wall, stays
#   on the margin's scale;
# - rooms of both families (`layout.kind=mixed`) growing from the smallest to the largest over 100 episodes, a new
#   one every 2 episodes, half the episodes from a random free start;
# - 1,000-step episodes that go on through bumps (-10 a contact step, sliding along the surface as the evaluations
#   do, so a taught episode shows a whole room and not only its way to the first bump) and end on the stuck rule;
#   the generalist's reward; Adam at 10x its learning rate (1e-3: on a teacher's steps its greedy action fits the
#   teacher's markedly better and sooner than at 1e-4, `bench/teacher_fit.py`), each sampled transition mirrored
#   left-right with probability 1/2 (`optim.mirror`: twice the teacher's states, the same room seen in a mirror).
# The budget: 180 training minutes in all (`budget_minutes`, the sum over the run's starts, from its history);
# `resume=true` goes on after a stop, and a run past its budget trains no more.
defaults:
  - override /reward: paper
  - override /model: d3qni2
  - override /perception: ground_truth
model: {views: [depth, dirt, map, motion], head: dueling_leaky}
init_from: pretrained/generalist.pt
bump: continue
contact: slide
layout: {kind: mixed, warmup: 0, every: 2, curriculum: 100}
random_starts: 0.5
stuck: {steps: 100}
reward: {k_c: 2.0, k_f: 1.0, k_a: -1}
n_steps: 10
loss: {function: smooth_l1}
max_episode_steps: 1000
random_episodes: 0
demonstrations: {teacher: seeker_explore, episodes: 40, share: 0.25, margin: 0.8, weight: 10.0, pretrain: 2000, label: every}
episodes: 3000
budget_minutes: 180
collector: {frames_per_batch: 16, workers: 8}
optim: {batch_size: 32, lr: 1.0e-3, mirror: true}
target: {tau: 0.005}
replay: {capacity: 50000}
exploration: {eps_init: 0.1, eps_end: 0.01, annealing_steps: 50000}
eval: {every: 100}
checkpoint: {every: 10, keep: 20}
logger: {name: navigator}
out: runs/navigator
