# Prioritized replay (the design card), TorchRL's TensorDictPrioritizedReplayBuffer.
defaults:
  - prioritized_schema
name: prioritized
capacity: 25000       # the paper's replay memory
storage: memmap       # memmap (uint8 frames on disk under out/replay) or memory
alpha: 0.6
beta: 0.4
store: frames         # frames: each frame once, re-stacked at sampling; stacks: both stacks per transition
