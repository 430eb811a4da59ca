"""Memory of a full D3QNI2 replay buffer of 25,000 transitions, as the training recipe builds it.

Fills the prioritized buffer (memmap storage by default, `--storage memory` for RAM) with random
collector batches of 8 workers and prints the process's anonymous memory (RssAnon, the RAM the buffer
holds on to), its file-backed pages (RssFile, page cache the kernel can drop) and the buffer's size on
disk. `--store frames` (the recipe's) keeps each frame once; `--store stacks` both stacks of every
transition. Targets (frames): at most 1 GB on disk and 256 MB of RAM.

    python bench/replay_memory.py [--capacity 25000] [--storage memmap] [--store frames] [--json]
"""

from __future__ import annotations

import argparse
import json
import logging
import tempfile
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

import cleannav.d3qn.config  # noqa: F401  (registers the schemas)
from cleannav.d3qn.factories import replay_from_config, replay_keys, store

CONFIG_DIR = str(Path(__file__).resolve().parents[1] / "recipes" / "config")
WORKERS, STEPS = 8, 50
TARGETS_MB = {"disk_mb": 1024, "ram_mb": 256}


def status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    return float("nan")


def collector_batch() -> TensorDict:
    """A (workers, steps) batch shaped as the collector's, random bytes, an episode cut every 7 steps."""
    shape = (WORKERS, STEPS)

    def stacks() -> dict:
        return {
            "depth_stack": torch.randint(0, 255, (*shape, 4, 128, 160), dtype=torch.uint8),
            "dirt_stack": torch.randint(0, 255, (*shape, 4, 77, 160), dtype=torch.uint8),
        }

    count = (torch.arange(STEPS) % 7).expand(shape).unsqueeze(-1)
    flags = {"done": count == 6, "terminated": count == 6, "truncated": torch.zeros(*shape, 1, dtype=torch.bool)}
    return TensorDict(
        {
            **stacks(),
            "action": torch.randint(0, 7, shape),
            "step_count": count,
            "next": {**stacks(), "reward": torch.randn(*shape, 1), **flags},
        },
        list(shape),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--capacity", type=int, default=25_000)
    parser.add_argument("--storage", default="memmap", choices=["memmap", "memory"])
    parser.add_argument("--store", default="frames", choices=["frames", "stacks"])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    if args.json:  # stdout holds the JSON object alone (torchrl logs its storages' start-up there)
        logging.getLogger("torchrl").setLevel(logging.WARNING)
    with tempfile.TemporaryDirectory(dir=".") as tmp, initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose(
            "train_d3qn",
            overrides=[
                f"replay.capacity={args.capacity}",
                f"replay.storage={args.storage}",
                f"replay.store={args.store}",
                f"collector.workers={WORKERS}",
                f"collector.frames_per_batch={WORKERS * STEPS}",
            ],
        )
        batch = collector_batch()
        before = status_mb("RssAnon")
        replay = replay_from_config(cfg, Path(tmp))
        for _ in range(0, args.capacity + WORKERS * STEPS, WORKERS * STEPS):
            store(replay, batch, replay_keys(cfg.model.views))
        replay.sample()
        disk = sum(f.stat().st_size for f in Path(tmp).rglob("*") if f.is_file()) / 2**20
        result = {
            "transitions": len(replay),
            "store": args.store,
            "storage": args.storage,
            "ram_mb": status_mb("RssAnon") - before,
            "rss_file_mb": status_mb("RssFile"),
            "disk_mb": disk,
            "kb_per_transition": disk / len(replay) * 1024,
        }
    result["within_targets"] = all(result[k] <= v for k, v in TARGETS_MB.items())
    if args.json:
        print(json.dumps(result))
        return
    print(
        f"{result['transitions']} transitions, store {args.store}, storage {args.storage}: RssAnon "
        f"+{result['ram_mb']:.0f} MB (target <= 256), RssFile {result['rss_file_mb']:.0f} MB, on disk "
        f"{disk:.0f} MB (target <= 1024; {result['kb_per_transition']:.0f} KB a transition)"
    )


if __name__ == "__main__":
    main()
