"""Evaluation speed: a row's runs alone, one after another (`lockstep=1`), against the same runs stepped side by side
in one process (`lockstep=0`: their FCRNO2 and Q-network one batch a step), in the same process at one torch thread
(a pool worker's share of this 2-core machine). Prints ms per run step for each, their ratio, and whether the runs
agree step for step.

    python bench/eval_speed.py [--policy "pretrained/generalist.pt reflex=explore"] [--runs 5] [--steps 400]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from cleannav.evaluation.protocol import Protocol, evaluate
from envs import load_world

KEYS = ("steps", "bumps", "contact_steps", "outcome", "visit_steps")


def timed(policy: str, world, runs: int, steps: int, lockstep: int) -> tuple[float, list[dict]]:
    """Seconds per run step, and the runs."""
    with tempfile.TemporaryDirectory() as out:
        began = time.perf_counter()
        result = evaluate(world, [policy], Path(out), Protocol(runs, steps, lockstep=lockstep))
        seconds = time.perf_counter() - began
    row = next(iter(result.values()))["runs"]
    return seconds / sum(r["steps"] for r in row), [{k: r[k] for k in KEYS} for r in row]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="pretrained/generalist.pt reflex=explore")
    parser.add_argument("--world", default="test")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--steps", type=int, default=400, help="each run's step cap")
    args = parser.parse_args()
    torch.set_num_threads(1)
    world = load_world(args.world)
    alone, runs_alone = timed(args.policy, world, args.runs, args.steps, 1)
    together, runs_together = timed(args.policy, world, args.runs, args.steps, 0)
    print(f"{args.policy!r}, {args.runs} runs of up to {args.steps} steps in {world.name}, 1 torch thread")
    print(f"alone (lockstep=1):        {alone * 1e3:.1f} ms a run step")
    print(f"side by side (lockstep=0): {together * 1e3:.1f} ms a run step, {alone / together:.2f}x")
    print(f"the same runs step for step: {runs_alone == runs_together}")


if __name__ == "__main__":
    main()
