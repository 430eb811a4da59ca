"""The compute device: CUDA when present, else the CPU (`device=auto` in every recipe), and torch's CPU threads."""

from __future__ import annotations

import os
import platform
from pathlib import Path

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


def describe_cpu() -> str:
    """This machine's CPU in one line: its model (from /proc/cpuinfo where there is one), the vector
    instructions torch uses on it, and its cores."""
    cpu = platform.processor() or platform.machine()
    try:
        names = [
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        ]
        cpu = names[0] if names else cpu
    except OSError:
        pass
    return f"{cpu} ({torch.backends.cpu.get_cpu_capability()}), {os.cpu_count()} cores"


def describe_machine(device: torch.device) -> str:
    """The machine a run's minutes were measured on, in one line: the CPU (`describe_cpu`), torch's threads,
    and the GPU when the run uses one."""
    text = f"{describe_cpu()}, torch {torch.get_num_threads()} threads"
    return f"{torch.cuda.get_device_name(device)}, {text}" if device.type == "cuda" else text
