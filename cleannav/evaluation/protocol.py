"""The test protocol (Sections IV-E to IV-H): evaluation-mode runs from the world's start with a
seeded start orientation each, until all dirt is visited or the step cap ("did not finish")."""

from __future__ import annotations

import contextlib
import itertools
import json
import multiprocessing
import os
import tempfile
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from cleannav.device import describe_cpu
from cleannav.evaluation.policies import (
    BUILTIN,
    PERCEPTION_VARIANTS,
    SCRIPTED_EYES,
    VARIANT_KINDS,
    check_known,
    make_policy,
)
from cleannav.files import atomic_write_bytes, read_png, save_png
from cleannav.loggers import log_image
from cleannav.measures import averages, run_measures
from cleannav.navigation.registry import REFLEXES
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

    def __post_init__(self) -> None:
        if self.runs < 1 or self.max_steps < 1:
            raise ValueError(f"runs, max_steps: need at least 1 each, got {self.runs}, {self.max_steps}")

    @classmethod
    def from_config(cls, cfg) -> Protocol:
        """The protocol of an evaluate config (`cleannav.evaluation.config.ProtocolConfig`'s fields)."""
        stuck = StuckRule(cfg.stuck_steps, cfg.stuck_distance)
        return cls(cfg.runs, cfg.max_steps, cfg.seed, stuck, cfg.contact, cfg.get("scripted_eyes", SCRIPTED_EYES))


@dataclass(frozen=True)
class Variants:
    """How each trained robot runs, every combination side by side as its own row: exploration rates
    (`epsilons`; 0 greedy, the DQN convention 0.05), scripted reflexes (`reflexes`: none, turn, walk, shield or
    explore; `cleannav.navigation.registry.REFLEXES`) and what it sees (`perceptions`: own or ground_truth;
    `PERCEPTION_VARIANTS`)."""

    epsilons: tuple[float, ...] = (0.0,)
    reflexes: tuple[str, ...] = ("none",)
    perceptions: tuple[str, ...] = ("own",)

    @classmethod
    def from_config(cls, cfg) -> Variants:
        """The variants of an evaluate config (`epsilons`, `reflexes`, `perceptions`: own where it names none)."""
        return cls(tuple(cfg.epsilons), tuple(cfg.reflexes), tuple(cfg.get("perceptions", ["own"])))

    def __post_init__(self) -> None:
        for field, noun, known in (
            ("reflexes", "reflex", REFLEXES),
            ("perceptions", "perception", PERCEPTION_VARIANTS),
        ):
            check_known(field, noun, getattr(self, field), known)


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


def run_episode(
    env, policy, max_steps: int, stuck: StuckRule = StuckRule(0), bar: tqdm | None = None, record: int = 0
) -> dict:
    """One evaluation run: every measure of `cleannav.measures.MEASURES` (steps, bump events, contact
    steps, simulated and wall time, dirt visited and the step of each visit, who drove), the route and the bump
    positions; `outcome` is finished, stuck (`stuck`) or did not finish (the step cap). `record` > 0 also keeps the
    first `record` steps' pictures as a TorchRL rollout (`recording`), for a video of the run itself.
    """
    td = env.reset()
    measures = run_measures()
    for measure in measures:
        measure.reset(td, _base(env).world)
    poses, bumps = [td["pose"].double().numpy()], []
    last_bumps, left = 0, int(td["dirt_left"])
    watch, outcome = StuckWatch(stuck, poses[0][:2]), "did not finish"
    steps, kept = 0, []
    for steps in range(1, max_steps + 1):
        td = env.step(policy(td))
        if steps <= record:
            kept.append(td.select(*RECORDED, strict=False).clone())
        td = td["next"]
        for measure in measures:
            measure.update(td, steps, policy)
        pose = td["pose"].double().numpy()
        poses.append(pose)
        if int(td["bumps"]) > last_bumps:
            last_bumps = int(td["bumps"])
            bumps.append(pose[:2])
        now = int(td["dirt_left"])
        is_stuck, left = watch.update(pose[:2], now < left), now
        if bar is not None and steps % 100 == 0:
            bar.update(100)
        if bool(td["done"]):
            outcome = "finished" if left == 0 else outcome
            break
        if is_stuck:
            outcome = "stuck"
            break
    run = {"finished": outcome == "finished", "outcome": outcome}
    for measure in measures:
        run.update(measure.record())
    return {
        **run,
        "route": np.array(poses),
        "bump_xy": np.array(bumps).reshape(-1, 2),
        **({"recording": torch.stack(kept)} if kept else {}),
    }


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


@dataclass(frozen=True)
class Job:
    """One run of the protocol: a policy (its spec, exploration rate, reflex and perception) in a world from seed
    `seed`, keeping the first `record` steps' pictures when `record` > 0."""

    spec: str
    world: World
    max_steps: int
    seed: int
    stuck: StuckRule
    epsilon: float = 0.0
    reflex: str = "none"
    record: int = 0
    contact: str = "stop"
    perception: str = "own"
    eyes: str = SCRIPTED_EYES


class Runner:
    """Runs jobs in this process, keeping each policy and its latest env between runs."""

    def __init__(self, policies: dict | None = None) -> None:
        self.policies, self.envs = dict(policies or {}), {}

    def __call__(self, job: Job, bar: tqdm | None = None) -> dict:
        policy = self.policies.get(job.spec)
        if policy is None:
            policy = self.policies[job.spec] = make_policy(job.spec, eyes=job.eyes)
        policy.epsilon, policy.reflex, policy.perception = job.epsilon, job.reflex, job.perception
        key, env = self.envs.get(job.spec, (None, None))
        needs = (job.world, job.max_steps, job.contact, job.perception, policy.sees())
        if key != needs:
            if env is not None:
                env.close()
            env = policy.make_env(job.world, job.max_steps, job.contact, job.perception)
            self.envs[job.spec] = (needs, env)
        env.set_seed(job.seed)
        policy.reset(job.seed, _base(env))
        return run_episode(env, policy, job.max_steps, job.stuck, bar, job.record)

    def close(self) -> None:
        for _, env in self.envs.values():
            env.close()
        self.envs = {}


PARENT_POLL_SECONDS = 1.0
_WORKER: Runner | None = None
"""A pool worker's own runner (its policies and envs)."""


def _start_worker(threads: int, parent: int) -> None:
    global _WORKER
    torch.set_num_threads(threads)
    _WORKER = Runner()
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _exit_with_parent(parent: int) -> None:
    """A pool worker busy with a long run outlives a parent killed by a signal (the pool only stops idle
    workers): it watches its parent (`parent`, the pool's process) and exits once it is another's child."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_SECONDS)
    os._exit(1)


def _run_in_worker(job: Job) -> dict:
    return _WORKER(job)


def run_pool(workers: int) -> ProcessPoolExecutor | contextlib.nullcontext:
    """`workers` > 1: a pool of that many processes (spawned; torch threads shared out among them), each
    running whole runs one at a time (a run's arithmetic is the one-process run's: one image a step);
    1: no pool (runs one after another here). Use as a context manager."""
    if workers < 1:
        raise ValueError(f"workers: need at least 1, got {workers}")
    if workers == 1:
        return contextlib.nullcontext()
    threads = max(1, torch.get_num_threads() // workers)
    return ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_start_worker,
        initargs=(threads, os.getpid()),
    )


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
    prepare_out(out)
    jobs = [
        (
            row,
            k,
            Job(
                row.spec,
                world,
                protocol.max_steps,
                protocol.seed + k,
                protocol.stuck,
                row.epsilon,
                row.reflex,
                recorder.steps if recorder is not None and row.records and k == 0 else 0,
                protocol.contact,
                row.perception,
                protocol.eyes,
            ),
        )
        for row in rows
        for k in range(protocol.runs)
    ]
    done: dict[str, list[dict]] = {row.name: [] for row in rows}
    ran = _run_jobs([job for *_, job in jobs], policies, pool, bars, [f"{row.name} run {k + 1}" for row, k, _ in jobs])
    for (spot, k, job), row in zip(jobs, ran):
        name = spot.name
        if job.record:
            recorder(name, row.pop("recording"))
        picture = out / "routes" / f"{file_stem(name)}_run{k + 1}.png"
        save_route_map(
            picture, world, row.pop("route"), row.pop("bump_xy"), title=f"{name} run {k + 1}:\n{run_caption(row)}"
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
    atomic_write_bytes(out / "results.json", json.dumps(results, indent=2).encode())
    atomic_write_bytes(out / "table.md", table(results).encode())
    save_png(out / "coverage.png", coverage_chart(results))
    return results


def _run_jobs(jobs: list[Job], policies: dict, pool: ProcessPoolExecutor | None, bars: bool, names: list[str]):
    """Each job's row, in the jobs' order: here one after another (a bar over each run's steps), or on the pool."""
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


SETTINGS = {"eps": "epsilons", "reflex": "reflexes", "perception": "perceptions"}
"""The settings a policy spec may pin after its name (`random reflex=explore`), and the variant each pins."""
DEFAULTS = {"epsilons": 0.0, "reflexes": "none", "perceptions": "own"}
"""Each variant's value in a row of a policy that does not take it."""


@dataclass(frozen=True)
class Row:
    """One row of an evaluation: policy spec `spec` (entry `index` of `policies`) run as `name` at exploration rate
    `epsilon`, with reflexes `reflex`, seeing through `perception`; `kinds` are the variants its policy takes."""

    name: str
    spec: str
    index: int
    kinds: tuple[str, ...]
    epsilon: float = 0.0
    reflex: str = "none"
    perception: str = "own"

    @property
    def records(self) -> bool:
        """Whether a recorder films its first run: a robot that sees (a trained one)."""
        return "epsilons" in self.kinds


def parse_spec(spec: str, index: int) -> tuple[str, dict[str, str]]:
    """A policy spec's name or path and the settings it pins (`eps=`, `reflex=`, `perception=`), errors naming
    `policies[index]`."""
    base, *pins = str(spec).split()
    settings = {}
    for pin in pins:
        key, sep, value = pin.partition("=")
        if not sep or key not in SETTINGS:
            known = ", ".join(f"{k}=" for k in SETTINGS)
            raise ValueError(f"policies[{index}]: {pin!r} is not a setting (after the policy: {known})")
        settings[key] = value
    return base, settings


def policy_rows(specs: list[str], variants: Variants = None, names: list[str] | None = None) -> list[Row]:
    """Every row of `specs` (names or paths, each with optional pinned settings: `random reflex=explore`): a policy
    runs once per combination of the `variants` it takes (`policies.VARIANT_KINDS`: a trained robot takes all,
    `dirt_seeker` reflexes and perceptions, `random` reflexes), a pinned setting in place of its variant's list.
    A row is named after its policy (`names`, default `row_names`), then each setting off its default
    (`x eps=0.05 reflex=walk perception=ground_truth`)."""
    variants = variants or Variants()
    parsed = [parse_spec(spec, i) for i, spec in enumerate(specs)]
    bases = list(dict.fromkeys(base for base, _ in parsed))
    base_names = dict(zip(bases, names or row_names(bases)))
    rows = []
    for index, (base, pins) in enumerate(parsed):
        kinds = variant_kinds(base)
        lists = {
            kind: _pinned(kind, pins[key], index) if key in pins else getattr(variants, kind)
            for key, kind in SETTINGS.items()
        }
        unused = [f"{key}=" for key, kind in SETTINGS.items() if key in pins and kind not in kinds]
        if unused:
            raise ValueError(f"policies[{index}]: {base} takes no {unused[0]} setting")
        for epsilon, reflex, perception in itertools.product(
            *(lists[kind] if kind in kinds else (DEFAULTS[kind],) for kind in SETTINGS.values())
        ):
            suffix = (
                (f" eps={float(epsilon):g}" if float(epsilon) else "")
                + (f" reflex={reflex}" if reflex != "none" else "")
                + (f" perception={perception}" if perception != "own" else "")
            )
            rows.append(Row(base_names[base] + suffix, base, index, kinds, float(epsilon), reflex, perception))
    seen = [row.name for row in rows]
    twice = next((name for name in seen if seen.count(name) > 1), None)
    if twice:
        raise ValueError(f"policies: row {twice!r} comes twice (each policy and setting once)")
    return rows


def checked_rows(
    specs: list[str], variants: Variants, eyes: str = SCRIPTED_EYES, names: list[str] | None = None
) -> tuple[list[Row], dict]:
    """`policy_rows`, with every policy loaded (scripted ones seeing with `eyes`) and every row checked against its
    policy (`check`: the views its reflexes read, the perception it can take): errors come before any run or write."""
    rows, policies = policy_rows(specs, variants, names), {}
    for row in rows:
        if row.spec not in policies:
            policies[row.spec] = make_policy(row.spec, row.index, eyes)
        policies[row.spec].check(row.index, row.reflex, row.perception)
    return rows, policies


def variant_kinds(base: str) -> tuple[str, ...]:
    """The variants a policy takes, from its class (`policies.ScriptedPolicy.variants`), without loading it."""
    return BUILTIN[base].variants if base in BUILTIN else VARIANT_KINDS


def _pinned(kind: str, value: str, index: int) -> tuple:
    """A pinned setting's value as its variant's one-entry list, checked as `Variants` checks the lists."""
    if kind == "epsilons":
        try:
            rate = float(value)
        except ValueError:
            rate = -1.0
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f"policies[{index}]: eps={value} is not a rate in [0, 1]")
        return (rate,)
    noun, known = ("reflex", REFLEXES) if kind == "reflexes" else ("perception", PERCEPTION_VARIANTS)
    check_known(f"policies[{index}]", noun, (value,), tuple(known))
    return (value,)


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
