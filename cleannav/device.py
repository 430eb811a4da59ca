"""The compute device: CUDA when present, else the CPU (`device=auto` in every recipe), and torch's CPU threads."""

from __future__ import annotations

import torch


def pick_device(name: str = "auto") -> torch.device:
    """`auto` is CUDA when present, else the CPU; any other name is passed to torch."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def set_threads(threads: int | None) -> None:
    """torch's intra-op CPU threads for this process (`threads=`); None keeps torch's default."""
    if threads is not None:
        torch.set_num_threads(threads)
