"""A training run's learning curve: its reward per episode and, for each snapshot it kept (`checkpoint.keep`), the
network alone (`reflexes=[none]`) on the validation suite of training-seed rooms (`ValidationSuite`): the finished
fraction with its interval and the median steps / oracle."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from cleannav.checkpoints import CheckpointError, load_checkpoint
from cleannav.d3qn.policy_file import CHECKPOINT_KIND
from cleannav.evaluation.protocol import Protocol
from cleannav.evaluation.rows import Variants
from cleannav.evaluation.suite import ValidationSuite, evaluate_suite
from cleannav.files import atomic_write_bytes, save_png
from cleannav.report.charts import line_chart, moving_average, reward_chart
from envs import World

SNAPSHOT = re.compile(r"checkpoint_(\d+)\.pt")


def snapshots(run: Path) -> list[tuple[int, Path]]:
    """The snapshots a run kept, (episodes, path) in order; a clear error naming the folder when it has none."""
    found = sorted((int(m.group(1)), p) for p in (run / "snapshots").glob("*.pt") if (m := SNAPSHOT.fullmatch(p.name)))
    if not found:
        raise CheckpointError(
            f"{run / 'snapshots'}: no checkpoint_<episodes>.pt snapshots (train with checkpoint.keep)"
        )
    return found


def validate(path: Path, out: Path, worlds: list[World], protocol: Protocol, pool=None, progress=None) -> dict:
    """One snapshot's network alone in the validation suite's `worlds` (its rooms resume from `out`): its summary
    row."""
    summary = evaluate_suite(worlds, [str(path)], out, protocol, Variants(), pool=pool, progress=progress)
    return next(row for name, row in summary["policies"].items() if name != "oracle")


def learning_curve(run: Path, out: Path, suite: ValidationSuite, protocol: Protocol, pool=None, progress=None) -> dict:
    """Every snapshot of `run` validated (`validate`, each under `out/episode_<n>`), and the run's rewards from its
    latest checkpoint; writes `curve.json`, `curve.png` (validation) and `reward.png` under `out`."""
    points, worlds = [], suite.worlds()
    for episodes, path in snapshots(run):
        row = validate(path, out / f"episode_{episodes:05d}", worlds, protocol, pool, progress)
        keys = ("finished_fraction", "finished_interval", "median_steps_over_oracle", "median_bumps")
        points.append({"episodes": episodes, **{k: row[k] for k in keys}})
    state = load_checkpoint(run / "checkpoint.pt", CHECKPOINT_KIND, ("history",))
    rewards = [float(h["reward"]) for h in state["history"]]
    minutes = state["history"][-1]["minutes"] if state["history"] else 0.0
    curve = {
        "run": str(run),
        "rooms": len(worlds),
        "runs_per_room": protocol.runs,
        "max_steps": protocol.max_steps,
        "training_minutes": minutes,
        "points": points,
        "reward_mean_20": moving_average(rewards, 20).tolist(),
    }
    atomic_write_bytes(out / "curve.json", json.dumps(curve, indent=2).encode())
    save_png(out / "curve.png", curve_chart(points, len(worlds), protocol.runs))
    save_png(out / "reward.png", reward_chart(rewards, f"{run.name}: training reward per episode", window=20))
    return curve


def curve_chart(points: list[dict], rooms: int, runs: int) -> np.ndarray:
    """The finished fraction of each snapshot with its 95 % interval over rooms, against training episodes."""
    x = [p["episodes"] for p in points]
    y = [p["finished_fraction"] for p in points]
    low, high = zip(*[p["finished_interval"] for p in points])
    title = f"network alone on {rooms} training-seed rooms ({runs} run(s) each): finished fraction, 95 % interval"
    name = "finished fraction"
    return line_chart({name: (x, y)}, title, "training episodes", "finished", bands={name: (low, high)})
