"""The test protocol (Sections IV-E to IV-H): evaluation-mode runs from the world's start with a
seeded start orientation each, until all dirt is visited or the step cap ("did not finish")."""

from __future__ import annotations

import contextlib
import copy
import json
import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDictBase
from tqdm import tqdm

from cleannav.device import describe_cpu
from cleannav.evaluation.policies import SCRIPTED_EYES, make_policy
from cleannav.evaluation.rows import Variants, checked_rows
from cleannav.files import atomic_write_bytes, read_png, save_png
from cleannav.loggers import log_image
from cleannav.measures import averages, run_measures
from cleannav.processes import worker_pool
from cleannav.report.charts import line_chart
from cleannav.report.route_map import save_route_map
from cleannav.report.tables import table
from envs import World
from envs.stuck import StuckRule, StuckWatch


def run_caption(run: dict) -> str:
    """How a run went, for its route map: "stuck, 1,377 steps, 1 bump"."""
    bumps = run["bumps"]
    return f"{run['outcome']}, {run['steps']:,} steps, {bumps} bump{'s' * (bumps != 1)}"


def file_stem(name: str) -> str:
    """A row's name as part of a file name: no spaces (`x reflex=walk` -> `x_reflex=walk`), so a link to it works."""
    return name.replace(" ", "_")


def _base(env):
    """The CleaningEnv under any transforms."""
    return env.base_env if hasattr(env, "base_env") else env


OUTCOMES = ("finished", "stuck", "did not finish")


@dataclass(frozen=True)
class Protocol:
    """How every run of an evaluation goes: `runs` a row, each capped at `max_steps` ("did not finish"), run k
    seeded `seed + k` (its start orientation and any randomness of the policy), ended early by the `stuck` rule, under
    the env's `contact` model (`CleaningEnv`: stop or slide)."""

    runs: int = 3
    max_steps: int = 100_000
    seed: int = 0
    stuck: StuckRule = StuckRule(0)
    contact: str = "stop"
    eyes: str = SCRIPTED_EYES
    """Whose FCRNO2 the scripted policies see with when they need a camera (`policies.SCRIPTED_EYES`)."""
    lockstep: int = 1
    """How many of a row's runs step side by side in one process (`run_lockstep`: their perception and Q-network
    one batch a step); 1: each run alone (`run_episode`), 0: all of a row's runs."""

    def __post_init__(self) -> None:
        if self.runs < 1 or self.max_steps < 1:
            raise ValueError(f"runs, max_steps: need at least 1 each, got {self.runs}, {self.max_steps}")
        if self.lockstep < 0:
            raise ValueError(f"lockstep: need 0 (all of a row's runs) or more, got {self.lockstep}")

    @classmethod
    def from_config(cls, cfg) -> Protocol:
        """The protocol of an evaluate config (`cleannav.evaluation.config.ProtocolConfig`'s fields)."""
        stuck = StuckRule(cfg.stuck_steps, cfg.stuck_distance)
        eyes, lockstep = cfg.get("scripted_eyes", SCRIPTED_EYES), cfg.get("lockstep", 1)
        return cls(cfg.runs, cfg.max_steps, cfg.seed, stuck, cfg.contact, eyes, lockstep)


RECORDED = (
    "pose",
    "bumps",
    ("next", "pose"),
    ("next", "bumps"),
    ("next", "pixels"),
    ("next", "depth"),
    ("next", "dirt"),
)
"""What a recorded run keeps of each step for its video (`cleannav.report.video`)."""


class RunRecord:
    """One run's record as it goes: every measure of `cleannav.measures.MEASURES`, the route, the bump positions,
    the stuck rule's watch and the outcome (finished, stuck or did not finish)."""

    def __init__(self, td: TensorDictBase, world: World, stuck: StuckRule) -> None:
        self.measures = run_measures()
        for measure in self.measures:
            measure.reset(td, world)
        self.poses, self.bumps = [td["pose"].double().numpy()], []
        self.last_bumps, self.left = 0, int(td["dirt_left"])
        self.watch, self.outcome = StuckWatch(stuck, self.poses[0][:2]), "did not finish"

    def update(self, td: TensorDictBase, steps: int, policy) -> bool:
        """After step `steps`, `td` its `next` tensordict: whether the run ended (all dirt visited, or stuck)."""
        for measure in self.measures:
            measure.update(td, steps, policy)
        pose = td["pose"].double().numpy()
        self.poses.append(pose)
        if int(td["bumps"]) > self.last_bumps:
            self.last_bumps = int(td["bumps"])
            self.bumps.append(pose[:2])
        now = int(td["dirt_left"])
        is_stuck, self.left = self.watch.update(pose[:2], now < self.left), now
        if bool(td["done"]):
            self.outcome = "finished" if self.left == 0 else self.outcome
            return True
        if is_stuck:
            self.outcome = "stuck"
        return is_stuck

    def result(self) -> dict:
        run = {"finished": self.outcome == "finished", "outcome": self.outcome}
        for measure in self.measures:
            run.update(measure.record())
        return {**run, "route": np.array(self.poses), "bump_xy": np.array(self.bumps).reshape(-1, 2)}


def run_episode(
    env, policy, max_steps: int, stuck: StuckRule = StuckRule(0), bar: tqdm | None = None, record: int = 0
) -> dict:
    """One evaluation run: every measure of `cleannav.measures.MEASURES` (steps, bump events, contact
    steps, simulated and wall time, dirt visited and the step of each visit, who drove), the route and the bump
    positions; `outcome` is finished, stuck (`stuck`) or did not finish (the step cap). `record` > 0 also keeps the
    first `record` steps' pictures as a TorchRL rollout (`recording`), for a video of the run itself.
    """
    td = env.reset()
    run = RunRecord(td, _base(env).world, stuck)
    kept = []
    for steps in range(1, max_steps + 1):
        td = env.step(policy(td))
        if steps <= record:
            kept.append(td.select(*RECORDED, strict=False).clone())
        td = td["next"]
        ended = run.update(td, steps, policy)
        if bar is not None and steps % 100 == 0:
            bar.update(100)
        if ended:
            break
    return {**run.result(), **({"recording": torch.stack(kept)} if kept else {})}


def run_lockstep(
    env, runs: list, policies: list, max_steps: int, stuck: StuckRule = StuckRule(0), record: int = 0
) -> list[dict]:
    """Several runs of one policy side by side, stepped together (`policies.lockstep`'s env, its CleaningEnvs
    `runs`, one policy copy each, already reset): each step the policy `prepare`s the runs still going as one batch
    (the Q-network on all their steps at once), then each of them `act`s. A run that ended no longer acts or counts,
    and is left out of the steps that follow (TorchRL's partial steps). Each run's record as `run_episode`'s;
    `record` > 0 films the first run's first steps."""
    td = env.reset()
    records = [RunRecord(td[k], run.world, stuck) for k, run in enumerate(runs)]
    done: list[dict | None] = [None] * len(runs)
    held, kept = torch.zeros(len(runs), dtype=torch.long), []
    for steps in range(1, max_steps + 1):
        going = torch.tensor([run is None for run in done])
        active = going.nonzero()[:, 0].tolist()
        now = td[going]  # the runs still going, one batch for their perception's and Q-network's part
        policies[0].prepare(now)
        for row, k in enumerate(active):
            held[k] = policies[k].act(now[row])
        # TorchRL's partial step: the runs that ended are not stepped (their renders and FCRNO2 skipped)
        td = env.step(td.set("action", held.clone()).set("_step", going))
        if steps <= record:
            kept.append(td[0].select(*RECORDED, strict=False).clone())
        td = td["next"]
        for k, policy in enumerate(policies):
            if done[k] is None and records[k].update(td[k], steps, policy):
                done[k] = records[k].result()  # now: its wall time is its own
        if all(run is not None for run in done):
            break
    done = [run if run is not None else record.result() for run, record in zip(done, records)]
    if kept:
        done[0]["recording"] = torch.stack(kept)
    return done


NEW_ROUTES = ".routes.new"
"""Where an evaluation draws its route maps until its results are complete (then they replace `routes/`)."""


def prepare_out(out: Path) -> None:
    """Check that `out` takes files before any run; an earlier evaluation's files stay until the new set is whole."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as err:
        raise ValueError(f"out: cannot write into {out} ({err.strerror or err})") from err
    shutil.rmtree(out / NEW_ROUTES, ignore_errors=True)  # a stopped evaluation's


def replace_routes(out: Path) -> None:
    """The new route maps in place of an earlier evaluation's (`routes/`), once every run of the new one is drawn."""
    old = out / ".routes.old"
    shutil.rmtree(old, ignore_errors=True)
    if (out / "routes").exists():
        (out / "routes").rename(old)
    (out / NEW_ROUTES).rename(out / "routes")
    shutil.rmtree(old, ignore_errors=True)


@dataclass(frozen=True)
class Job:
    """Runs of the protocol side by side: a policy (its spec, exploration rate, reflex and perception) in a world,
    one run from each of `seeds` (`run_lockstep`), keeping the first run's first `record` steps' pictures when
    `record` > 0."""

    spec: str
    world: World
    max_steps: int
    seeds: tuple[int, ...]
    stuck: StuckRule
    epsilon: float = 0.0
    reflex: str = "none"
    record: int = 0
    contact: str = "stop"
    perception: str = "own"
    eyes: str = SCRIPTED_EYES


class Runner:
    """Runs jobs in this process, keeping each policy and its latest env between jobs."""

    def __init__(self, policies: dict | None = None) -> None:
        self.policies, self.envs = dict(policies or {}), {}

    def __call__(self, job: Job, bar: tqdm | None = None) -> list[dict]:
        """The job's runs, in the order of its seeds: one run alone (`run_episode`) or several side by side."""
        policy = self.policies.get(job.spec)
        if policy is None:
            policy = self.policies[job.spec] = make_policy(job.spec, eyes=job.eyes)
        policy.epsilon, policy.reflex, policy.perception = job.epsilon, job.reflex, job.perception
        key, (env, runs) = self.envs.get(job.spec, (None, (None, None)))
        needs = (job.world, job.max_steps, job.contact, job.perception, policy.sees(), len(job.seeds))
        if key != needs:
            if env is not None:
                env.close()
            env, runs = policy.make_runs(job.world, job.max_steps, list(job.seeds), job.contact, job.perception)
            self.envs[job.spec] = (needs, (env, runs))
        copies = [policy] if len(runs) == 1 else [copy.copy(policy) for _ in runs]
        for seed, run, each in zip(job.seeds, runs, copies):
            run.set_seed(seed)
            each.reset(seed, run)
        if len(runs) == 1:
            return [run_episode(env, policy, job.max_steps, job.stuck, bar, job.record)]
        return run_lockstep(env, runs, copies, job.max_steps, job.stuck, job.record)

    def close(self) -> None:
        for _, (env, _) in self.envs.values():
            env.close()
        self.envs = {}


_WORKER: Runner | None = None
"""A pool worker's own runner (its policies and envs)."""


def _start_worker(threads: int) -> None:
    global _WORKER
    torch.set_num_threads(threads)
    _WORKER = Runner()


def _run_in_worker(job: Job) -> list[dict]:
    return _WORKER(job)


def run_pool(workers: int) -> ProcessPoolExecutor | contextlib.nullcontext:
    """`workers` > 1: a pool of that many processes (`cleannav.processes`; torch threads shared out among them), each
    running whole runs one at a time (a run's arithmetic is the one-process run's: one image a step);
    1: no pool (runs one after another here). Use as a context manager."""
    if workers < 1:
        raise ValueError(f"workers: need at least 1, got {workers}")
    if workers == 1:
        return contextlib.nullcontext()
    threads = max(1, torch.get_num_threads() // workers)
    return worker_pool(workers, (__name__,), _start_worker, (threads,))


def evaluate(
    world: World,
    specs: list[str],
    out: Path,
    protocol: Protocol = Protocol(),
    variants: Variants = Variants(),
    *,
    names: list[str] | None = None,
    progress=None,
    bars: bool = False,
    recorder=None,
    pool: ProcessPoolExecutor | None = None,
) -> dict:
    """Run every policy `protocol.runs` times; write results.json, table.md, route maps and the coverage figure.

    A trained checkpoint is run once per combination of `variants` (rows `x`, `x eps=0.05`, `x reflex=turn`, ...);
    `names` names the rows (default: `row_names`); `progress`, when given, is called with each row's name, run index
    and run; `bars` shows a progress bar over each run's steps; `recorder` (with `steps`), when given, is called with
    the name and the recorded rollout of the first run of each row of a trained robot; `pool` (`run_pool`) runs the
    runs side by side, each the same as run here.
    """
    if isinstance(specs, str) or not specs:
        raise ValueError(f"policies: expected a non-empty list of policies, got {specs!r}")
    rows, policies = checked_rows(specs, variants, protocol.eyes, names)
    for row in rows:  # a trained robot's weights fitted to its network, in this world, before anything is written
        policies[row.spec].fit(world, protocol.max_steps, protocol.contact, row.perception)
    prepare_out(out)
    size = protocol.lockstep or protocol.runs
    jobs = [
        (
            row,
            first,
            Job(
                row.spec,
                world,
                protocol.max_steps,
                tuple(protocol.seed + k for k in range(first, min(first + size, protocol.runs))),
                protocol.stuck,
                row.epsilon,
                row.reflex,
                recorder.steps if recorder is not None and row.records and first == 0 else 0,
                protocol.contact,
                row.perception,
                protocol.eyes,
            ),
        )
        for row in rows
        for first in range(0, protocol.runs, size)
    ]
    done: dict[str, list[dict]] = {row.name: [] for row in rows}
    labels = [f"{row.name} run{'s' * (len(job.seeds) > 1)} {_span(first, len(job.seeds))}" for row, first, job in jobs]
    ran = _run_jobs([job for *_, job in jobs], policies, pool, bars, labels)
    each = ((row, first + i, job, run) for (row, first, job), runs in zip(jobs, ran) for i, run in enumerate(runs))
    for spot, k, job, row in each:
        name = spot.name
        if job.record and k == 0:
            recorder(name, row.pop("recording"))
        picture = out / "routes" / f"{file_stem(name)}_run{k + 1}.png"
        save_route_map(
            out / NEW_ROUTES / picture.name,
            world,
            row.pop("route"),
            row.pop("bump_xy"),
            title=f"{name} run {k + 1}:\n{run_caption(row)}",
        )
        done[name].append({**row, "route_map": str(picture)})
        if progress:
            progress(name, k, row)
    machine = describe_cpu()  # the wall times' machine (evaluation runs on the CPU)
    results = {
        row.name: {
            "policy": row.spec,
            "epsilon": row.epsilon,
            "reflex": row.reflex if "reflexes" in row.kinds else "-",
            "contact": protocol.contact,
            "perception": row.perception if "perceptions" in row.kinds else "-",
            **policies[row.spec].describe(),
            "machine": machine,
            "runs": done[row.name],
            "averages": averages(done[row.name]),
        }
        for row in rows
    }
    replace_routes(out)
    atomic_write_bytes(out / "results.json", json.dumps(results, indent=2).encode())
    atomic_write_bytes(out / "table.md", table(results).encode())
    save_png(out / "coverage.png", coverage_chart(results))
    return results


def _span(first: int, count: int) -> str:
    """Runs `first` .. `first + count - 1` counted from 1: "2", "1-3"."""
    return f"{first + 1}" if count == 1 else f"{first + 1}-{first + count}"


def _run_jobs(jobs: list[Job], policies: dict, pool: ProcessPoolExecutor | None, bars: bool, names: list[str]):
    """Each job's runs, in the jobs' order: here one after another (a bar over each job's steps), or on the pool."""
    if pool is not None:
        futures = [pool.submit(_run_in_worker, job) for job in jobs]
        for future in tqdm(futures, desc="runs", unit="run", leave=False, disable=not bars):
            yield future.result()
        return
    runner = Runner(policies)
    try:
        for job, name in zip(jobs, names):
            with tqdm(total=job.max_steps, desc=name, unit="step", leave=False, disable=not bars) as bar:
                yield runner(job, bar)
    finally:
        runner.close()


def log_results(logger, results: dict[str, dict], out: Path) -> None:
    """Send the averages, the coverage figure and the route maps to the logger (wandb or CSV)."""
    if logger is None:
        return
    for name, result in results.items():
        logger.log_metrics(_scalars(f"eval/{name}", result["averages"]), step=0)
        for k, run in enumerate(result["runs"]):
            log_image(logger, out / "logged", f"eval/{name}_route_run{k + 1}", read_png(run["route_map"]), 0)
    log_image(logger, out / "logged", "eval/coverage", read_png(out / "coverage.png"), 0)
    logger.close()


def _scalars(prefix: str, values: dict) -> dict[str, float]:
    """`values` as flat scalars for a logger (`prefix/key`, a dict's entries as `prefix/key/part`), None left out."""
    out = {}
    for key, value in values.items():
        if isinstance(value, dict):
            out.update(_scalars(f"{prefix}/{key}", value))
        elif value is not None:
            out[f"{prefix}/{key}"] = value
    return out


def coverage_chart(results: dict[str, dict]) -> np.ndarray:
    """Dirt visited over steps, the mean over each policy's runs."""
    horizon = max(r["steps"] for result in results.values() for r in result["runs"])
    grid = np.linspace(0, horizon, 300)
    series = {}
    for name, result in results.items():
        counts = [np.searchsorted(np.array(r["visit_steps"]), grid, side="right") for r in result["runs"]]
        series[name] = (grid, np.mean(counts, axis=0))
    return line_chart(series, "dirt visited over steps (mean of runs)", "steps", "dirt spots visited", integer_y=True)
