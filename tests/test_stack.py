"""The pinned stack: torchrl's compiled extension (behind prioritized replay) must load."""

import torch


def test_torchrl_extension_imports():
    import torchrl._torchrl  # noqa: F401


def test_prioritized_sampler_builds_and_samples():
    from torchrl.data import LazyTensorStorage, PrioritizedReplayBuffer

    buffer = PrioritizedReplayBuffer(alpha=0.6, beta=0.4, storage=LazyTensorStorage(16), batch_size=4)
    buffer.extend(torch.arange(8.0))
    sample, info = buffer.sample(return_info=True)
    assert sample.shape == (4,) and "index" in info
