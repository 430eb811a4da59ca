"""The protocol's measures (`cleannav.measures`) against a hand-computed run, and a new measure as one
class that reaches the runs, the averages, Table II and a suite's summary."""

from __future__ import annotations

import json
import statistics
from types import SimpleNamespace

import pytest
import torch
from tensordict import TensorDict

from cleannav import measures
from cleannav.evaluation.protocol import Protocol, evaluate
from cleannav.evaluation.suite import summarize, summary_table
from cleannav.measures import Measure, averages, run_measures
from envs import load_world


def step(dirt_left: int, bumps: int, contact_steps: int, w: float = 0.0) -> TensorDict:
    return TensorDict(
        {
            "dirt_left": torch.tensor([dirt_left]),
            "bumps": torch.tensor([bumps]),
            "contact_steps": torch.tensor([contact_steps]),
            "velocity": torch.tensor([0.4, w]),
        }
    )


def test_every_measure_of_a_hand_made_run():
    """3 spots, 1 within reach at the start; 4 steps: a visit at step 2 and at step 4, bump events at steps 1 and
    4 (a contact of steps 1-2, another at 4), the network driving twice, the escape turn and the guard once each."""
    world = SimpleNamespace(dirt=[(0, 0), (1, 1), (2, 2)])
    drivers = ["network", "EscapeTurn", "network", "MapGuard"]
    tds = [step(2, 1, 1), step(1, 1, 2), step(1, 1, 2), step(0, 2, 3)]
    run = {}
    for measure in (each := run_measures()):
        measure.reset(step(2, 0, 0), world)
    for k, (td, driver) in enumerate(zip(tds, drivers), 1):
        for measure in each:
            measure.update(td, k, SimpleNamespace(driver=driver))
    for measure in each:
        run.update(measure.record())
    assert (run["steps"], run["bumps"], run["contact_steps"]) == (4, 2, 3)
    assert run["sim_seconds"] == pytest.approx(0.8)
    assert (run["dirt_visited"], run["dirt_total"], run["visit_steps"]) == (3, 3, [0, 2, 4])
    assert run["who_drove"] == {"EscapeTurn": 0.25, "MapGuard": 0.25, "network": 0.5}
    assert run["wall_seconds"] >= 0


def test_the_averages_take_steps_and_times_over_the_finished_runs_and_the_rest_over_every_run():
    one = {
        "finished": True,
        "outcome": "finished",
        "steps": 10,
        "sim_seconds": 2.0,
        "bumps": 1,
        "contact_steps": 4,
        "dirt_visited": 3,
        "wall_seconds": 1.0,
        "who_drove": {"network": 1.0},
    }
    two = {
        **one,
        "finished": False,
        "outcome": "stuck",
        "steps": 30,
        "sim_seconds": 6.0,
        "bumps": 3,
        "who_drove": {"network": 0.5, "FrontierExplorer": 0.5},
    }
    a = averages([one, two])
    assert (a["runs"], a["finished"], a["stuck"], a["steps"], a["sim_seconds"], a["bumps"]) == (2, 1, 1, 10, 2.0, 2)
    assert a["who_drove"] == {"FrontierExplorer": 0.25, "network": 0.75}
    assert averages([two])["steps"] is None


class TurningSteps(Measure):
    """Steps with a turn rate in force: a measure as a user would add one."""

    key, heading, suite_key, suite_heading = "turning_steps", "Avg. turning steps", "median_turning", "median turning"

    def reset(self, td, world):
        self.n = 0

    def update(self, td, step, policy):
        self.n += abs(float(td["velocity"][1])) > 1e-6

    def record(self):
        return {"turning_steps": self.n}


def test_a_new_measure_is_one_class_in_the_list(monkeypatch, tiny_path, tmp_path):
    monkeypatch.setattr(measures, "MEASURES", (*measures.MEASURES, TurningSteps))
    world = load_world(tiny_path)
    results = evaluate(world, ["random", "oracle"], tmp_path / "eval", Protocol(2, 40))
    saved = json.loads((tmp_path / "eval" / "results.json").read_text())
    runs = saved["random"]["runs"]
    assert all(isinstance(r["turning_steps"], int) and 0 <= r["turning_steps"] <= r["steps"] for r in runs)
    assert saved["random"]["averages"]["turning_steps"] == pytest.approx(sum(r["turning_steps"] for r in runs) / 2)
    assert "| Avg. turning steps |" in (tmp_path / "eval" / "table.md").read_text()
    assert [r["who_drove"] for r in runs] == [{"random": 1.0}] * 2
    summary = {"rooms": 1, "runs_per_room": 2, "max_steps": 40, "policies": summarize({world.name: results})}
    turning = statistics.median(r["turning_steps"] for r in runs)
    assert summary["policies"]["random"]["median_turning"] == turning
    headings = (
        "| policy | finished [95 % interval] | median steps / oracle | median bump events a run | median turning |"
    )
    assert headings in summary_table(summary)
    assert f"| {turning:g} [{turning:g}, {turning:g}] | random 100% |" in summary_table(summary)  # one room: no spread
