"""The test protocol's per-run measures, as habitat-lab's `Measure`: each is reset at a run's start, updated after
every step, and records the run's values. Table II's averages, the suite's summary, a sweep's aggregate and the
tables all iterate over `MEASURES`, so a new metric is one class here and one entry in that list."""

from __future__ import annotations

import math
import time
from collections import Counter
from typing import Any

import numpy as np
from tensordict import TensorDictBase

from envs import World
from envs.robot import DT


def format_steps(steps: float | None) -> str:
    """Average steps to visit all dirt, or "did not finish" when no run did."""
    return f"{steps:,.0f}" if steps is not None else "did not finish"


def format_time(seconds: float | None) -> str:
    """A simulated duration as the paper writes it ("1h 42m 52s", "28m 35s"); "-" when unknown."""
    if seconds is None:
        return "-"
    h, rest = divmod(int(round(seconds)), 3600)
    return f"{h}h {rest // 60:02d}m {rest % 60:02d}s" if h else f"{rest // 60}m {rest % 60:02d}s"


class Measure:
    """One per-run metric. `key` names its value in a run's record and in the averages; `heading` is its Table II
    column (None: not in the table); `over_finished` averages it over the finished runs only (the paper's steps and
    times: a run that did not finish has none); `missing` stands in for a row recorded before the measure existed;
    `digits` are a sweep's aggregate's. A suite summarizes it when `suite_key` is set: the median over all runs of
    `suite_value`, under `suite_heading`."""

    key: str
    heading: str | None = None
    over_finished = False
    missing: Any = 0
    digits = 0
    numeric = True
    suite_key: str | None = None
    suite_heading = ""

    def reset(self, td: TensorDictBase, world: World) -> None:
        """A run starts in `world`: `td` is the env's reset tensordict."""

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        """After step `step` (from 1): `td` is the step's `next` tensordict, `policy` the policy that acted."""

    def record(self) -> dict[str, Any]:
        """The run's values, keyed (at least `key`)."""
        raise NotImplementedError

    @classmethod
    def average(cls, values: list) -> Any:
        """The mean of the runs' values (None for no runs)."""
        return float(np.mean(values)) if values else None

    @classmethod
    def cell(cls, average: Any, result: dict) -> str:
        """The Table II cell of an evaluated policy's average (`result`: its results.json row)."""
        return f"{average:,.0f}"

    @classmethod
    def suite_value(cls, run: dict, oracle_steps: float) -> float:
        """A run's value in the suite's median."""
        return run[cls.key]

    @classmethod
    def suite_cell(cls, median: float | None) -> str:
        return f"{median:g}"


class Steps(Measure):
    """Steps of the run (Table II: to visit all dirt, over the finished runs); in a suite, the median of steps over
    the oracle's mean steps in the same room, a run that did not finish counting as infinitely long."""

    key, heading, over_finished = "steps", "Avg. steps", True
    suite_key, suite_heading = "median_steps_over_oracle", "median steps / oracle"

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.steps = 0

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        self.steps = step

    def record(self) -> dict[str, Any]:
        return {"steps": self.steps}

    @classmethod
    def cell(cls, average: Any, result: dict) -> str:
        return format_steps(average)

    @classmethod
    def suite_value(cls, run: dict, oracle_steps: float) -> float:
        return run["steps"] / oracle_steps if run["finished"] else math.inf

    @classmethod
    def suite_cell(cls, median: float | None) -> str:
        return f"{median:.2f}" if median is not None else "did not finish"


class BumpEvents(Measure):
    """Bump events, the first step of each contact (a bumper press, as the paper counts bumps)."""

    key, heading, digits = "bumps", "Avg. bumps", 1
    suite_key, suite_heading = "median_bumps", "median bump events a run"

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        self.bumps = int(td["bumps"])

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.bumps = 0

    def record(self) -> dict[str, Any]:
        return {"bumps": self.bumps}


class ContactSteps(Measure):
    """Every step whose motion touched an obstacle (the steps spent pressed against something)."""

    key, heading = "contact_steps", "Avg. contact steps"

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.steps = int(td["contact_steps"])

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        self.steps = int(td["contact_steps"])

    def record(self) -> dict[str, Any]:
        return {"contact_steps": self.steps}


class SimSeconds(Measure):
    """Simulated time of the run (Table II's testing time, over the finished runs): steps x 0.2 s."""

    key, heading, over_finished, missing = "sim_seconds", "Avg. testing time (simulated)", True, None

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.steps = 0

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        self.steps = step

    def record(self) -> dict[str, Any]:
        return {"sim_seconds": self.steps * DT}

    @classmethod
    def cell(cls, average: Any, result: dict) -> str:
        return format_time(average)


class DirtVisited(Measure):
    """Spots visited (those within reach at the start count, at step 0), of how many, and the step of each visit."""

    key, heading, digits = "dirt_visited", "Avg. dirt visited", 1

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.total, self.left = len(world.dirt), int(td["dirt_left"])
        self.visits = [0] * (self.total - self.left)

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        now = int(td["dirt_left"])
        self.visits += [step] * (self.left - now)
        self.left = now

    def record(self) -> dict[str, Any]:
        return {"dirt_visited": self.total - self.left, "dirt_total": self.total, "visit_steps": self.visits}

    @classmethod
    def cell(cls, average: Any, result: dict) -> str:
        return f"{average:.1f} / {result['runs'][0]['dirt_total']}"


class WallSeconds(Measure):
    """Wall-clock seconds of the run on this machine (`machine` in results.json)."""

    key, heading = "wall_seconds", "Avg. wall time"

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.began = time.perf_counter()

    def record(self) -> dict[str, Any]:
        return {"wall_seconds": time.perf_counter() - self.began}

    @classmethod
    def cell(cls, average: Any, result: dict) -> str:
        return f"{average:.1f} s"


class WhoDrove(Measure):
    """The share of the run's steps each part chose: the policy's own choice (`network` for a trained robot, the
    script's name for a scripted one), each reflex that took the wheels, and a guard where it replaced the action
    (the policy's `driver` after each step). The average is each part's mean share over the runs."""

    key, numeric, missing = "who_drove", False, None

    def reset(self, td: TensorDictBase, world: World) -> None:
        self.counts: Counter = Counter()

    def update(self, td: TensorDictBase, step: int, policy: Any) -> None:
        self.counts[getattr(policy, "driver", type(policy).__name__)] += 1

    def record(self) -> dict[str, Any]:
        steps = sum(self.counts.values())
        return {"who_drove": {part: n / steps for part, n in sorted(self.counts.items())} if steps else {}}

    @classmethod
    def average(cls, values: list) -> Any:
        parts = sorted({part for shares in values for part in shares})
        return {part: float(np.mean([shares.get(part, 0.0) for shares in values])) for part in parts}


MEASURES: tuple[type[Measure], ...] = (Steps, BumpEvents, ContactSteps, SimSeconds, DirtVisited, WallSeconds, WhoDrove)
"""Every run's measures, in Table II's column order; the functions below read it when they are called."""


def run_measures() -> list[Measure]:
    """A fresh set of measures for one run."""
    return [measure() for measure in MEASURES]


def table_measures() -> tuple[type[Measure], ...]:
    """The measures with a Table II column."""
    return tuple(m for m in MEASURES if m.heading is not None)


def suite_measures() -> tuple[type[Measure], ...]:
    """The measures a suite's summary gives the median of."""
    return tuple(m for m in MEASURES if m.suite_key is not None)


def numeric_measures() -> tuple[type[Measure], ...]:
    """The measures whose values are numbers (a sweep's aggregate gives their mean and spread)."""
    return tuple(m for m in MEASURES if m.numeric)


def averages(runs: list[dict]) -> dict:
    """Table II's averages: how many runs finished or got stuck, then each measure's average over its runs (the
    finished ones where `over_finished`)."""
    done = [r for r in runs if r["finished"]]
    stuck = sum(r["outcome"] == "stuck" for r in runs)
    out: dict[str, Any] = {"runs": len(runs), "finished": len(done), "stuck": stuck}
    for measure in MEASURES:
        rows = [r for r in (done if measure.over_finished else runs) if measure.key in r]
        out[measure.key] = measure.average([r[measure.key] for r in rows])
    return out
