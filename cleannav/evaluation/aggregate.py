"""A sweep's training runs gathered per configuration, seeds pooled (`recipes/aggregate.py`): each
configuration's reward curve as the mean over seeds with a +- std band (one picture), and Table II's columns as
mean +- std over seeds and runs, written as JSON, Markdown and PNG.

A job is a folder of the sweep holding a D3QNI2 `checkpoint.pt`; its configuration is its folder name (the
job's overrides, `cleannav.sweeps`) less `seed`, and a table row names only the settings that differ between
the sweep's configurations. Each job is evaluated once by the paper's protocol into `<job>/eval/` (kept and
reused while the protocol's settings stay the same).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cleannav.checkpoints import load_checkpoint
from cleannav.d3qn.policy_file import CHECKPOINT_KIND
from cleannav.digests import code_stamp, file_digest, world_digest
from cleannav.evaluation.protocol import Protocol, evaluate
from cleannav.files import atomic_write_bytes, save_png
from cleannav.measures import numeric_measures, table_measures
from cleannav.report.charts import seeds_chart
from cleannav.sweeps import job_settings
from envs import World


@dataclass
class SweepJob:
    """One training run of a sweep: its folder, its overrides, its seed and its episodes' rewards."""

    folder: Path
    settings: dict[str, str]
    seed: int
    rewards: list[float]


def sweep_jobs(sweep: Path, allow_missing: bool = False) -> tuple[list[SweepJob], list[str]]:
    """The sweep's training runs, in folder order, and the job folders that hold no checkpoint (refused unless
    `allow_missing`: a sweep with a job still running or failed is not the sweep launched). A folder whose name is no
    job's (no `key=value`) is left out with a one-line warning; an error names the sweep when it holds no run."""
    if not Path(sweep).is_dir():
        raise ValueError(f"sweep: {sweep} is not a folder (a hydra multirun's hydra.sweep.dir)")
    jobs, missing = [], []
    for folder in sorted(p for p in Path(sweep).iterdir() if p.is_dir() and not p.name.startswith(".")):
        settings = job_settings(folder.name)
        if settings is None:
            if folder.name not in ("aggregate", "eval"):
                print(f"sweep: {folder} is not a job folder (its name holds no key=value); left out", flush=True)
            continue
        checkpoint = folder / "checkpoint.pt"
        if not checkpoint.is_file():
            missing.append(folder.name)
            continue
        state = load_checkpoint(checkpoint, CHECKPOINT_KIND, ("config.seed", "history"))
        rewards = [float(h["reward"]) for h in state["history"]]
        jobs.append(SweepJob(folder, settings, int(state["config"]["seed"]), rewards))
    if missing and not allow_missing:
        raise ValueError(
            f"sweep: {len(missing)} job folder{'s' * (len(missing) != 1)} of {sweep} hold no checkpoint.pt "
            f"({', '.join(missing)}); finish them, or set allow_missing=true to aggregate the others"
        )
    if not jobs:
        raise ValueError(f"sweep: {sweep} holds no training run (no <job>/checkpoint.pt)")
    return jobs, missing


def configurations(jobs: list[SweepJob]) -> dict[str, list[SweepJob]]:
    """Jobs grouped by their settings less `seed`, each group named by the settings that vary between groups."""
    groups: dict[tuple, list[SweepJob]] = {}
    for job in jobs:
        key = tuple(sorted((k, v) for k, v in job.settings.items() if k != "seed"))
        groups.setdefault(key, []).append(job)
    varying = sorted({k for key in groups for k, v in key if any(dict(other).get(k) != v for other in groups)})
    return {
        (", ".join(f"{k}={dict(key).get(k, '-')}" for k in varying) or "all"): members
        for key, members in groups.items()
    }


def evaluate_job(job: SweepJob, world: World, protocol: Protocol) -> list[dict]:
    """The job's protocol runs in `world`: read from `<job>/eval/results.json` when it holds these settings (the
    world's and the checkpoint's digests and the code's among them), else run and written there."""
    out = job.folder / "eval"
    stamp = {
        "world": world.name,
        "world_sha256": world_digest(world),
        "checkpoint_sha256": file_digest(job.folder / "checkpoint.pt"),
        "code": code_stamp(),
        "runs": protocol.runs,
        "max_steps": protocol.max_steps,
        "seed": protocol.seed,
        "stuck_steps": protocol.stuck.steps,
        "stuck_distance": protocol.stuck.distance,
        "contact": protocol.contact,
    }
    saved = out / "protocol.json"
    if saved.is_file() and (out / "results.json").is_file() and _read_json(saved) == stamp:
        results = _read_json(out / "results.json")
        if isinstance(results, dict) and results and all("runs" in row for row in results.values()):
            return next(iter(results.values()))["runs"]
        print(f"{out / 'results.json'}: not an evaluation's results; run again", flush=True)
    results = evaluate(world, [str(job.folder / "checkpoint.pt")], out, protocol, names=[f"seed{job.seed}"])
    atomic_write_bytes(saved, json.dumps(stamp, indent=2).encode())
    return next(iter(results.values()))["runs"]


def _read_json(path: Path):
    """A saved file's JSON, or None (with a one-line warning naming it) when it is empty or corrupt."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        print(f"{path}: unreadable ({err}); run again", flush=True)
        return None


def mean_std(values: list[float]) -> dict:
    """{"mean", "std", "n"} of the values (population std; None for no values)."""
    if not values:
        return {"mean": None, "std": None, "n": 0}
    return {"mean": float(np.mean(values)), "std": float(np.std(values)), "n": len(values)}


def configuration_stats(jobs: list[SweepJob], runs: dict[str, list[dict]]) -> dict:
    """One configuration's seeds, final 50-episode reward over seeds, and Table II's columns over seeds and runs."""
    pooled = [run for job in jobs for run in runs[str(job.folder)]]
    finished = [run for run in pooled if run["finished"]]
    columns = {
        m.key: mean_std([run[m.key] for run in (finished if m.over_finished else pooled) if m.key in run])
        for m in numeric_measures()
    }
    return {
        "seeds": [job.seed for job in jobs],
        "jobs": [job.folder.name for job in jobs],
        "episodes": [len(job.rewards) for job in jobs],
        "reward_last_50": mean_std([float(np.mean(job.rewards[-50:])) for job in jobs if job.rewards]),
        "runs": len(pooled),
        "finished": len(finished),
        "stuck": sum(r["outcome"] == "stuck" for r in pooled),
        **columns,
    }


def reward_picture(groups: dict[str, list[SweepJob]], window: int) -> np.ndarray:
    """Every configuration's reward curve, mean over seeds with a +- std band."""
    return seeds_chart(
        {name: [job.rewards for job in jobs] for name, jobs in groups.items()},
        window,
        f"Episode reward, {window}-episode mean over seeds (band: +- std)",
    )


def _cell(stat: dict, digits: int = 0) -> str:
    return "-" if stat["mean"] is None else f"{stat['mean']:,.{digits}f} +- {stat['std']:,.{digits}f}"


def aggregate_table(stats: dict[str, dict]) -> str:
    """Markdown: a row per configuration, mean +- std over seeds (reward) and over seeds and runs (each measure with a
    Table II column, `table_measures`)."""
    headings = [
        "configuration",
        "seeds",
        "final 50-ep. reward",
        "finished",
        "stuck",
        *(m.heading for m in table_measures()),
    ]
    lines = ["| " + " | ".join(headings) + " |", "|---" * len(headings) + "|"]
    for name, s in stats.items():
        cells = [
            name,
            str(len(s["seeds"])),
            _cell(s["reward_last_50"], 2),
            f"{s['finished']}/{s['runs']}",
            str(s["stuck"]),
        ]
        cells += [_cell(s[m.key], m.digits) for m in table_measures()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def aggregate_sweep(
    sweep: Path, world: World, protocol: Protocol, out: Path, window: int = 50, allow_missing: bool = False
) -> dict:
    """Evaluate every job of `sweep` (or reuse its evaluation) and write aggregate.json, aggregate.md and
    rewards.png under `out`; returns the per-configuration statistics. Job folders without a checkpoint are refused
    unless `allow_missing`, and then named in the table."""
    jobs, missing = sweep_jobs(sweep, allow_missing)
    groups = configurations(jobs)
    out.mkdir(parents=True, exist_ok=True)
    runs_of = {str(job.folder): evaluate_job(job, world, protocol) for jobs in groups.values() for job in jobs}
    stats = {name: configuration_stats(jobs, runs_of) for name, jobs in groups.items()}
    summary = {
        "sweep": str(sweep),
        "world": world.name,
        "runs_per_job": protocol.runs,
        "max_steps": protocol.max_steps,
        "missing": missing,
        "configurations": stats,
    }
    note = f"\nMissing (no checkpoint, left out): {', '.join(missing)}.\n" if missing else ""
    atomic_write_bytes(out / "aggregate.json", json.dumps(summary, indent=2).encode())
    atomic_write_bytes(out / "aggregate.md", (aggregate_table(stats) + note).encode())
    save_png(out / "rewards.png", reward_picture(groups, window))
    return stats
