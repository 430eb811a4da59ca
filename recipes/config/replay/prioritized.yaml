# Prioritized replay (the design card), TorchRL's TensorDictPrioritizedReplayBuffer.
defaults:
  - prioritized_schema
name: prioritized
capacity: 25000       # the paper's replay memory
storage: memmap       # memmap (uint8 stacks on disk under out/replay) or memory
alpha: 0.6
beta: 0.4
