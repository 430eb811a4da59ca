"""The learning curve: a run's snapshots validated on training-seed rooms of both families, and its clear errors."""

from __future__ import annotations

import json
import shutil

import pytest

from cleannav.checkpoints import CheckpointError
from cleannav.evaluation.curve import learning_curve, snapshots
from cleannav.evaluation.protocol import Protocol
from cleannav.evaluation.suite import ValidationSuite
from envs.layouts import TRAINING_ROOM_SEEDS


def test_the_validation_suite_holds_rooms_and_apartments_of_training_seeds():
    worlds = ValidationSuite(rooms=2, first_seed=5).worlds()
    assert [w.name for w in worlds] == [
        "validation_room_5",
        "validation_room_6",
        "validation_apartment_5",
        "validation_apartment_6",
    ]
    with pytest.raises(ValueError, match="validation.first_seed"):
        ValidationSuite(rooms=2, first_seed=TRAINING_ROOM_SEEDS - 1).worlds()


def test_a_run_without_snapshots_is_named(tmp_path):
    with pytest.raises(CheckpointError, match="snapshots.*checkpoint.keep"):
        snapshots(tmp_path)


def test_each_snapshot_is_validated_and_the_curve_drawn(trained_run, tmp_path):
    run = tmp_path / "run"
    (run / "snapshots").mkdir(parents=True)
    checkpoint = trained_run / "d3qn" / "checkpoint.pt"
    shutil.copy(checkpoint, run / "checkpoint.pt")
    for episodes in (2, 1):
        shutil.copy(checkpoint, run / "snapshots" / f"checkpoint_{episodes:05d}.pt")
    (run / "snapshots" / "notes.pt").touch()  # not a snapshot's name: left alone
    out = tmp_path / "curve"
    curve = learning_curve(run, out, ValidationSuite(rooms=1, first_seed=7), Protocol(runs=1, max_steps=15))
    assert [p["episodes"] for p in curve["points"]] == [1, 2]
    assert all(0.0 <= p["finished_fraction"] <= 1.0 for p in curve["points"])
    first, second = ({k: v for k, v in p.items() if k != "episodes"} for p in curve["points"])
    assert first == second  # the same weights in the same rooms and seeds
    assert json.loads((out / "curve.json").read_text())["rooms"] == 2
    assert (out / "curve.png").stat().st_size > 0 and (out / "reward.png").stat().st_size > 0
    assert sorted(p.name for p in out.iterdir()) == [
        "curve.json",
        "curve.png",
        "episode_00001",
        "episode_00002",
        "reward.png",
    ]
