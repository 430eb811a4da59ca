"""Training speed on a shared machine: FCRNO2 (`cpu` preset) training images/s and D3QNI2 updates/s
(batch 32, forward and backward) at each torch thread count, alone and beside one busy process.

A second process should slow a run by no more than the share of the CPU it takes (half, on 2 cores);
the thread count that holds this is the one to pass as `threads=` when another job shares the machine.

    python bench/shared_machine.py [--threads 2 1] [--steps 6] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time

import torch
from fcrn_speed import train_images_per_s

from cleannav.perception import BYTE_SCALES
from modules.d3qn import D3QNI2


def d3qn_updates_per_s(steps: int) -> float:
    """Forward and backward of D3QNI2 on a batch of 32 stacks (the update's bulk), per second."""
    net = D3QNI2(scales=BYTE_SCALES)
    depth = torch.randint(0, 255, (32, 4, 128, 160), dtype=torch.uint8)
    dirt = torch.randint(0, 255, (32, 4, 77, 160), dtype=torch.uint8)
    net(depth, dirt).sum().backward()
    began = time.perf_counter()
    for _ in range(steps):
        net(depth, dirt).sum().backward()
    return steps / (time.perf_counter() - began)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[2, 1])
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    rows = []
    for busy in (False, True):
        hog = subprocess.Popen(["bash", "-c", "while :; do :; done"]) if busy else None
        try:
            for threads in args.threads:
                torch.set_num_threads(threads)
                rows.append(
                    {
                        "busy_neighbour": busy,
                        "threads": threads,
                        "fcrno2_images_per_s": train_images_per_s("cpu", args.steps, torch.device("cpu")),
                        "d3qn_updates_per_s": d3qn_updates_per_s(args.steps),
                    }
                )
        finally:
            if hog is not None:
                hog.kill()
    if args.json:
        print(json.dumps(rows))
        return
    for r in rows:
        print(
            f"{'beside a busy process' if r['busy_neighbour'] else 'alone':22s} threads {r['threads']}: FCRNO2 "
            f"{r['fcrno2_images_per_s']:6.1f} images/s, D3QNI2 {r['d3qn_updates_per_s']:5.2f} updates/s"
        )


if __name__ == "__main__":
    main()
