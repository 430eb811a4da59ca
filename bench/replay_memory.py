"""Memory of a full D3QNI2 replay buffer: 25,000 transitions of both uint8 stacks (now and next).

Fills the prioritized buffer the training recipe builds (memmap storage by default, `--storage
memory` for RAM) with random transitions and prints the process's anonymous memory (RssAnon, the
RAM the buffer holds on to), its file-backed pages (RssFile, page cache the kernel can drop) and
the buffer's size on disk. Target: at most 2 GB of RAM.

    python bench/replay_memory.py [--capacity 25000] [--storage memmap]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from cleannav.d3qn.factories import make_replay

CONFIG_DIR = str(Path(__file__).resolve().parents[1] / "recipes" / "config")


def status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    return float("nan")


def transitions(n: int) -> TensorDict:
    def stacks() -> dict:
        return {"depth_stack": torch.randint(0, 255, (n, 4, 128, 160), dtype=torch.uint8),
                "dirt_stack": torch.randint(0, 255, (n, 4, 77, 160), dtype=torch.uint8)}
    flags = {k: torch.zeros(n, 1, dtype=torch.bool) for k in ("done", "terminated", "truncated")}
    return TensorDict({**stacks(), "action": torch.randint(0, 7, (n,)),
                       "next": {**stacks(), "reward": torch.randn(n, 1), **flags}}, [n])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--capacity", type=int, default=25_000)
    parser.add_argument("--storage", default="memmap", choices=["memmap", "memory"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=".") as tmp, initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose("train_d3qn", overrides=[f"replay.capacity={args.capacity}", f"replay.storage={args.storage}"])
        before = status_mb("RssAnon")
        replay = make_replay(cfg, Path(tmp))
        chunk = transitions(500)
        for start in range(0, args.capacity, 500):
            replay.extend(chunk[: min(500, args.capacity - start)])
        replay.sample()
        disk = sum(f.stat().st_size for f in Path(tmp).rglob("*") if f.is_file()) / 2 ** 20
        print(f"{len(replay)} transitions, storage {args.storage}: RssAnon +{status_mb('RssAnon') - before:.0f} MB "
              f"(target <= 2048), RssFile {status_mb('RssFile'):.0f} MB, on disk {disk:.0f} MB "
              f"({disk / len(replay) * 1024:.0f} KB a transition)")


if __name__ == "__main__":
    main()
