# @package _global_
# CleanNav's configuration #2, stage 2 of 2: the stage-1 robot (experiment=cleannav_2_base) fine-tuned with the
# stuck rule in training (an episode 100 steps within 1 m with no dirt visited ends with a bump's -10) under the
# sliding contact model, bump=end kept: it learns to leave the spots where it circled or pressed on. 92,080
# frames (the budget of the measured seeds), no random first episodes (the robot already acts).
defaults:
  - cleannav_2_base
init_from: runs/cleannav_2_base/checkpoint.pt
stuck: {steps: 100}
contact: slide
random_episodes: 0
max_frames: 92080
logger: {name: cleannav_2}
out: runs/cleannav_2
