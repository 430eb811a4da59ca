# @package _global_
# A generalist for rooms it has never seen in one fine-tune: the shipped cleannav_2 robot fine-tuned in a new
# procedural room every 5 episodes (the generalist preset's rooms and settings), on an FCRNO2 that saw procedural
# rooms (perception.checkpoint=...: collect_dataset procedural_rooms=0.5, then train_fcrno2; README), with the
# bumper turn in the loop (reflex=turn) and bump=continue: a press no longer ends the episode, the turn takes the
# wheels (-10 each contact step, Eq. 6) and the robot learns what to do after it, under the sliding contact
# model. 92,080 frames (the cleannav_2 stage-2 budget). Evaluate it with 'reflexes=[explore]' (its own map beside
# the network, as pretrained/generalist.pt is shown) or 'reflexes=[turn]' (as it trained).
defaults:
  - generalist
init_from: pretrained/cleannav_2.pt
bump: continue
reflex: turn
contact: slide
random_episodes: 0
max_frames: 92080
eval: {every: 100}
checkpoint: {every: 25}
logger: {name: generalist_turn}
out: runs/generalist_turn
