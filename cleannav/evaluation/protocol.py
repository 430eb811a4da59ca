"""The test protocol (Sections IV-E to IV-H): evaluation-mode runs from the world's start with a
seeded start orientation each, until all dirt is visited or the step cap ("did not finish")."""

from __future__ import annotations

import json
import tempfile
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cleannav.files import atomic_write_bytes, read_png, save_png
from cleannav.loggers import log_image
from cleannav.report.charts import line_chart
from cleannav.evaluation.policies import make_policy
from cleannav.report.route_map import save_route_map
from cleannav.report.tables import table
from envs import World
from envs.robot import DT


def _base(env):
    """The CleaningEnv under any transforms."""
    return env.base_env if hasattr(env, "base_env") else env


@dataclass(frozen=True)
class StuckRule:
    """A run ends as `stuck` once the robot has stayed within `distance` m of one point (the mean of its last
    `steps` positions) and visited no dirt for `steps` steps (`steps=0`: never), so a frozen robot, or one
    circling on the spot (up to 2 x `distance` across), costs seconds, not its whole step cap."""

    steps: int = 300
    distance: float = 1.0


OUTCOMES = ("finished", "stuck", "did not finish")


def run_episode(env, policy, max_steps: int, stuck: StuckRule = StuckRule(0), bar: tqdm | None = None) -> dict:
    """One evaluation run; keeps only the route, bump positions and the steps of each dirt visit.

    `bumps` are bump events (the first step of each contact), `contact_steps` every step in contact;
    `outcome` is finished, stuck (`stuck`) or did not finish (the step cap).
    """
    td = env.reset()
    total = len(_base(env).world.dirt)
    poses, bumps, visits = [td["pose"].double().numpy()], [], []
    last_bumps, left = 0, int(td["dirt_left"])
    visits += [0] * (total - left)
    window, outcome = deque([poses[0][:2]], maxlen=stuck.steps + 1), "did not finish"  # since the last dirt visit
    began = time.perf_counter()
    steps = 0
    for steps in range(1, max_steps + 1):
        td = env.step(policy(td))["next"]
        pose = td["pose"].double().numpy()
        poses.append(pose)
        if int(td["bumps"]) > last_bumps:
            last_bumps = int(td["bumps"])
            bumps.append(pose[:2])
        now = int(td["dirt_left"])
        visits += [steps] * (left - now)
        if now < left:
            window.clear()
        window.append(pose[:2])
        left = now
        if bar is not None and steps % 100 == 0:
            bar.update(100)
        if bool(td["done"]):
            outcome = "finished" if left == 0 else outcome
            break
        if stuck.steps and len(window) > stuck.steps and _within(window, stuck.distance):
            outcome = "stuck"
            break
    return {"steps": steps, "bumps": last_bumps, "contact_steps": int(td["contact_steps"]),
            "finished": outcome == "finished", "outcome": outcome, "sim_seconds": steps * DT,
            "wall_seconds": time.perf_counter() - began, "dirt_visited": total - left, "dirt_total": total,
            "visit_steps": visits, "route": np.array(poses), "bump_xy": np.array(bumps).reshape(-1, 2)}


def _within(points: deque, distance: float) -> bool:
    """Whether every point lies within `distance` of their mean."""
    xy = np.asarray(points)
    return bool(np.hypot(*(xy - xy.mean(0)).T).max() <= distance)


def record_run(spec: str, world: World, steps: int, seed: int = 0):
    """One run of a camera policy (a policy file or checkpoint) as a TorchRL rollout of at most `steps` steps,
    pictures included, for a video; it starts as the protocol's run `seed` does."""
    policy = make_policy(spec)
    if not policy.looks:
        raise ValueError(f"video: {spec!r} renders nothing; a video needs a trained robot")
    env = policy.make_env(world, steps)
    try:
        env.set_seed(seed)
        policy.reset(seed, _base(env))
        return env.rollout(steps, policy)
    finally:
        env.close()


def averages(runs: list[dict]) -> dict:
    """Table II's averages; steps and times over the finished runs only (the paper's #6 had none)."""
    done = [r for r in runs if r["finished"]]
    mean = lambda key, rows: float(np.mean([r[key] for r in rows])) if rows else None  # noqa: E731
    return {"runs": len(runs), "finished": len(done), "stuck": sum(r["outcome"] == "stuck" for r in runs),
            "steps": mean("steps", done), "bumps": mean("bumps", runs), "contact_steps": mean("contact_steps", runs),
            "sim_seconds": mean("sim_seconds", done), "wall_seconds": mean("wall_seconds", runs),
            "dirt_visited": mean("dirt_visited", runs)}


def row_names(specs: list[str]) -> list[str]:
    """A unique table row per policy: its name, a checkpoint's stem (its folder's name for `checkpoint.pt`),
    and a `-2`, `-3` ... suffix where two would still share one."""
    names: list[str] = []
    for spec in specs:
        path = Path(spec)
        base = (path.parent.name if path.stem == "checkpoint" else path.stem) if spec.endswith(".pt") else spec
        name, k = base, 1
        while name in names:
            k += 1
            name = f"{base}-{k}"
        names.append(name)
    return names


def prepare_out(out: Path) -> None:
    """Check that `out` takes files before any run, and remove the route maps of an earlier evaluation."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as err:
        raise ValueError(f"out: cannot write into {out} ({err.strerror or err})") from err
    for old in (out / "routes").glob("*_run*.png"):
        old.unlink()


def evaluate(world: World, specs: list[str], runs: int, out: Path, max_steps: int = 100_000, seed: int = 0,
             progress=None, stuck: StuckRule = StuckRule(0), epsilons: tuple[float, ...] = (0.0,),
             bars: bool = False, names: list[str] | None = None) -> dict:
    """Run every policy `runs` times; write results.json, table.md, route maps and the coverage figure.

    A trained checkpoint is run once per exploration rate in `epsilons` (0: greedy; rows `x` and
    `x eps=0.05`); `stuck` ends frozen runs; `bars` shows a progress bar over each run's steps; `names` names
    the rows (default: `row_names`).
    """
    if isinstance(specs, str) or not specs:
        raise ValueError(f"policies: expected a non-empty list of policies, got {specs!r}")
    if runs < 1 or max_steps < 1:
        raise ValueError(f"runs, max_steps: need at least 1 each, got {runs}, {max_steps}")
    policies = [make_policy(spec, i) for i, spec in enumerate(specs)]
    prepare_out(out)
    results: dict[str, dict] = {}
    for name, spec, policy, epsilon in _variants(names or row_names(specs), specs, policies, epsilons):
        env, rows = policy.make_env(world, max_steps), []
        for k in range(runs):
            env.set_seed(seed + k)
            policy.reset(seed + k, _base(env))
            with tqdm(total=max_steps, desc=f"{name} run {k + 1}", unit="step", leave=False, disable=not bars) as bar:
                row = run_episode(env, policy, max_steps, stuck, bar)
            picture = out / "routes" / f"{name}_run{k + 1}.png"
            save_route_map(picture, world, row.pop("route"), row.pop("bump_xy"),
                           title=f"{name} run {k + 1}: {row['outcome']}, {row['steps']} steps, "
                                 f"{row['bumps']} bumps")
            rows.append({**row, "route_map": str(picture)})
            if progress:
                progress(name, k, row)
        env.close()
        results[name] = {"policy": spec, "epsilon": epsilon, **policy.describe(), "runs": rows,
                         "averages": averages(rows)}
    atomic_write_bytes(out / "results.json", json.dumps(results, indent=2).encode())
    atomic_write_bytes(out / "table.md", table(results).encode())
    save_png(out / "coverage.png", coverage_chart(results))
    return results


def _variants(names: list[str], specs: list[str], policies: list, epsilons: tuple[float, ...]):
    """(row name, spec, policy, epsilon) for each row: a trained checkpoint once per epsilon."""
    for name, spec, policy in zip(names, specs, policies):
        if not policy.looks:
            yield name, spec, policy, 0.0
            continue
        for epsilon in epsilons:
            policy.epsilon = float(epsilon)
            yield (name if epsilon == 0 else f"{name} eps={epsilon:g}"), spec, policy, float(epsilon)


def log_results(logger, results: dict[str, dict], out: Path) -> None:
    """Send the averages, the coverage figure and the route maps to the logger (wandb or CSV)."""
    if logger is None:
        return
    for name, result in results.items():
        logger.log_metrics({f"eval/{name}/{k}": v for k, v in result["averages"].items() if v is not None}, step=0)
        for k, run in enumerate(result["runs"]):
            log_image(logger, out / "logged", f"eval/{name}_route_run{k + 1}", read_png(run["route_map"]), 0)
    log_image(logger, out / "logged", "eval/coverage", read_png(out / "coverage.png"), 0)
    logger.close()


def coverage_chart(results: dict[str, dict]) -> np.ndarray:
    """Dirt visited over steps, the mean over each policy's runs."""
    horizon = max(r["steps"] for result in results.values() for r in result["runs"])
    grid = np.linspace(0, horizon, 300)
    series = {}
    for name, result in results.items():
        counts = [np.searchsorted(np.array(r["visit_steps"]), grid, side="right") for r in result["runs"]]
        series[name] = (grid, np.mean(counts, axis=0))
    return line_chart(series, "dirt visited over steps (mean of runs)", "steps", "dirt spots visited", integer_y=True)
