"""Procedural rooms: every room of 200 seeds valid by search, one room per seed, the oracle finishing a
sample, world files written and read back, `layout=procedural` training rooms, and the unseen-room suite."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cleannav.evaluation.protocol import Protocol, StuckRule, evaluate
from cleannav.evaluation.suite import UnseenSuite, suite_worlds, summarize
from envs import CleaningEnv, LayoutSchedule, Rules, load_world
from envs.geometry import FreeSpace, clearance
from envs.layouts import TRAINING_ROOM_SEEDS
from envs.procedural import PASSAGE, RoomSpec, generate_room
from envs.world import (
    FLOOR_COLOR,
    ROBOT_RADIUS,
    VISIT_RADIUS,
    Box,
    Cylinder,
    Prism,
    parse_world,
    save_world,
    world_to_dict,
)
from tests.conftest import oracle_run
from tests.recipe_runner import run_here

ROOT = Path(__file__).resolve().parents[1]


def test_every_room_of_200_seeds_is_valid_by_search():
    spec, shapes = RoomSpec(), set()
    for seed in range(200):
        room = generate_room(seed)
        assert spec.size[0] <= room.size <= spec.size[1] and room.size / room.tile == round(room.size / room.tile)
        assert spec.obstacles[0] <= len(room.obstacles) <= spec.obstacles[1]
        assert spec.dirt[0] <= len(room.dirt) <= spec.dirt[1]
        shapes |= {type(o) for o in room.obstacles}
        wide = FreeSpace(room, PASSAGE / 2)  # through passages PASSAGE wide, from the start
        assert all(wide.can_reach(x, y) for x, y in room.dirt_centers), seed
        robot = FreeSpace(room, ROBOT_RADIUS)
        assert all(robot.can_visit(x, y, VISIT_RADIUS) for x, y in room.dirt_centers), seed
        parse_world(world_to_dict(room), source=f"room {seed}")  # the world file's own checks
    assert shapes == {Box, Cylinder, Prism}


@pytest.mark.parametrize("seed", [3, 11])
def test_free_space_is_the_clearance_of_every_cell_and_its_flood_is_closed(seed):
    """The free mask, measured near each obstacle's box only, is the clearance test of every cell against every
    obstacle; the reachable cells hold the start, are free, and every free 4-neighbour of one is reachable too;
    `can_visit` is the brute-force test over every cell."""
    room = generate_room(seed)
    for radius in (PASSAGE / 2, ROBOT_RADIUS):
        space = FreeSpace(room, radius)
        assert (space.free.ravel() == (clearance(space.centers, room.obstacles, room.size) >= radius)).all()
        reached = space.reachable
        assert reached[space.cell(room.start.x, room.start.y)] and not (reached & ~space.free).any()
        for axis in (0, 1):
            for shift in (1, -1):
                neighbour = np.roll(
                    reached, shift, axis
                )  # the wrapped-around edge row is outside the walls: never free
                assert not (neighbour & space.free & ~reached).any()
        for x, y in room.dirt_centers:
            near = np.hypot(space.centers[:, 0] - x, space.centers[:, 1] - y) < VISIT_RADIUS
            assert space.can_visit(x, y, VISIT_RADIUS) == bool(reached.ravel()[near].any())


def test_one_room_per_seed_and_rooms_differ():
    assert generate_room(7) == generate_room(7)
    a, b = generate_room(7), generate_room(8)
    assert (a.size, a.obstacles, a.dirt, a.floor_color) != (b.size, b.obstacles, b.dirt, b.floor_color)
    assert len({generate_room(s).wall_color for s in range(5)}) == 5 and load_world("test").floor_color == FLOOR_COLOR


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_oracle_finishes_a_generated_room(seed, tmp_path):
    room = generate_room(seed)
    run = evaluate(room, ["oracle"], tmp_path, Protocol(1, 20_000, stuck=StuckRule()))["oracle"]["runs"][0]
    assert run["finished"] and run["dirt_visited"] == len(room.dirt)


def test_the_oracle_finishes_every_room_of_the_unseen_suite():
    """With the suite's stuck rule: before the oracle looked ahead for obstacles, it pressed on against one
    in 4 of these 20 rooms (1,000,007, 1,000,014, 1,000,016, 1,000,019) until the rule ended every run."""
    for room in UnseenSuite(with_test=False).worlds():
        assert oracle_run(room, 10_000)["finished"], room.name


def test_a_room_written_as_a_world_file_reads_back_equal(tmp_path):
    room = generate_room(11)
    path = save_world(room, tmp_path / "room.yaml")
    back = load_world(path)
    assert (back.size, back.obstacles, back.dirt, back.start, back.wall_color, back.floor_color) == (
        room.size,
        room.obstacles,
        room.dirt,
        room.start,
        room.wall_color,
        room.floor_color,
    )


def test_layout_procedural_trains_in_a_new_room_every_k_episodes_and_resumes_it():
    env = CleaningEnv(
        "train", layout=LayoutSchedule(kind="procedural", warmup=1, every=2), seed=3, rules=Rules(max_steps=5)
    )
    try:
        names, floors = [], []
        for _ in range(5):
            td = env.reset()
            names.append(env.world.name)
            floors.append(td["pixels"][-1, 80].clone())  # the floor just ahead, bottom row
        assert names[0] == "train" and names[1] == names[2] != names[3] == names[4]
        assert not np.array_equal(floors[0].numpy(), floors[1].numpy())
        state = env.resume_state()
        again = CleaningEnv(
            "train", layout=LayoutSchedule(kind="procedural", warmup=1, every=2), seed=99, rules=Rules(max_steps=5)
        )
        again.load_resume_state(state)
        again.reset()
        assert again.world.name == names[4] and again.world.dirt == env.world.dirt
        again.close()
    finally:
        env.close()
    assert isinstance(state["layout"], int) and 0 <= state["layout"] < TRAINING_ROOM_SEEDS


def test_suite_summary_against_hand_computation():
    def runs(*steps):  # None: did not finish
        return {
            "runs": [
                {"steps": s or 999, "finished": s is not None, "bumps": b, "outcome": "x"}
                for s, b in zip(steps, (1, 4))
            ],
            "averages": {"bumps": 2.5},
        }

    rooms = {
        "a": {"oracle": runs(100, 100), "robot": runs(150, None)},
        "b": {"oracle": runs(200, 200), "robot": runs(300, 500)},
    }
    robot = summarize(rooms)["robot"]
    # ratios 1.5, inf, 1.5, 2.5: the median of four is the mean of 1.5 and 2.5
    assert robot["finished_fraction"] == 0.75 and robot["median_steps_over_oracle"] == 2.0
    assert robot["median_bumps"] == 2.5 and summarize(rooms)["oracle"]["median_steps_over_oracle"] == 1.0
    rooms["b"]["robot"] = runs(None, None)
    assert summarize(rooms)["robot"]["median_steps_over_oracle"] is None  # the median run did not finish


def test_the_unseen_suite_is_fixed_and_disjoint_from_training_rooms(tmp_path):
    worlds = UnseenSuite(rooms=2).worlds()
    assert [w.name for w in worlds] == [f"unseen_{TRAINING_ROOM_SEEDS}", f"unseen_{TRAINING_ROOM_SEEDS + 1}", "test"]
    with pytest.raises(ValueError, match="unseen.first_seed: 5 is a training room's seed"):
        UnseenSuite(first_seed=5).worlds()
    with pytest.raises(ValueError, match="suite: expected 'unseen', 'apartments' or a folder of world files"):
        suite_worlds(str(tmp_path), UnseenSuite())
    save_world(generate_room(1), tmp_path / "mine.yaml")
    assert [w.name for w in suite_worlds(str(tmp_path), UnseenSuite())] == ["room_1"]


def test_evaluate_suite_unseen_writes_the_summary(tmp_path):
    done = run_here(
        "evaluate",
        "suite=unseen",
        "unseen.rooms=1",
        "unseen.with_test=false",
        "policies=[random]",
        "runs=1",
        "max_steps=60",
        f"out={tmp_path}",
        "progress_bars=false",
    )
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["rooms"] == 1 and set(summary["policies"]) == {"random", "oracle"}
    assert 0 <= summary["policies"]["random"]["finished_fraction"] <= 1
    assert (tmp_path / "route_maps_random.png").is_file() and (tmp_path / "rooms.json").is_file()
    assert math.isfinite(summary["policies"]["oracle"]["median_bumps"])


def test_a_stopped_suite_resumes_the_rooms_it_finished(tmp_path, tiny_path, monkeypatch):
    import cleannav.evaluation.suite as suite

    tiny = load_world(tiny_path)
    other = parse_world({**world_to_dict(tiny), "name": "other"})
    protocol = Protocol(1, 40, stuck=StuckRule())
    first = suite.evaluate_suite([tiny, other], ["random"], tmp_path, protocol)
    ran = []
    real = suite.evaluate
    monkeypatch.setattr(suite, "evaluate", lambda world, *a, **k: ran.append(world.name) or real(world, *a, **k))
    assert suite.evaluate_suite([tiny, other], ["random"], tmp_path, protocol) == first and ran == []  # read back
    (tmp_path / "rooms" / "other" / suite.SETTINGS).unlink()  # stopped before "other" was done
    assert suite.evaluate_suite([tiny, other], ["random"], tmp_path, protocol) == first and ran == ["other"]
    suite.evaluate_suite(
        [tiny, other], ["random"], tmp_path, dataclasses.replace(protocol, max_steps=41)
    )  # another step cap: every room again
    assert ran == ["other", "tiny", "other"]


def test_training_in_procedural_rooms_smoke(tmp_path):
    from hydra import compose, initialize_config_dir

    from cleannav.d3qn.training import train_d3qn

    with initialize_config_dir(config_dir=str(ROOT / "recipes" / "config"), version_base=None):
        cfg = compose(
            "train_d3qn",
            overrides=[
                "perception=ground_truth",
                "layout.kind=procedural",
                "layout.warmup=0",
                "layout.every=1",
                f"out={tmp_path}",
                "logger.backend=none",
                "replay.storage=memory",
                "episodes=3",
                "random_episodes=1",
                "eval.every=0",
                "checkpoint.every=1",
                "max_episode_steps=12",
            ],
        )
    result = train_d3qn(cfg)
    assert result["episodes"] == 3 and all(h["length"] <= 12 for h in result["history"])


def test_a_suite_refuses_two_rooms_of_one_name_naming_both_files(tmp_path):
    from cleannav.evaluation.suite import evaluate_suite

    for folder in ("a", "b"):
        save_world(generate_room(1), tmp_path / folder / "room.yaml")
    worlds = [load_world(tmp_path / "a" / "room.yaml"), load_world(tmp_path / "b" / "room.yaml")]
    with pytest.raises(ValueError, match=r"suite: .*a/room\.yaml and .*b/room\.yaml are both named 'room_1'"):
        evaluate_suite(worlds, ["random"], tmp_path / "out", Protocol(1, 5))
    assert not (tmp_path / "out").exists()


def test_a_resumed_suite_runs_a_room_again_when_a_policy_file_or_a_room_saved_without_the_oracle_changed(
    tmp_path, tiny_path, monkeypatch, capsys
):
    """Policies are stamped by the bytes of their file, not their path: another robot copied over the same path
    (or the same robot exported again) runs every room again, saying why; so does a room whose saved results lack
    the oracle's row."""
    import shutil

    import cleannav.evaluation.suite as suite

    robot = tmp_path / "robot.pt"
    shutil.copy(ROOT / "pretrained" / "table1_2.pt", robot)
    tiny = load_world(tiny_path)
    protocol = Protocol(1, 3, stuck=StuckRule())
    suite.evaluate_suite([tiny], [str(robot)], tmp_path / "out", protocol)
    ran = []
    real = suite.evaluate
    monkeypatch.setattr(suite, "evaluate", lambda world, *a, **k: ran.append(world.name) or real(world, *a, **k))
    suite.evaluate_suite([tiny], [str(robot)], tmp_path / "out", protocol)
    assert ran == []  # the same file: read back
    shutil.copy(ROOT / "pretrained" / "cleannav_2.pt", robot)
    suite.evaluate_suite([tiny], [str(robot)], tmp_path / "out", protocol)
    assert ran == ["tiny"] and "tiny: run again (policies changed since it was saved)" in capsys.readouterr().out
    results = tmp_path / "out" / "rooms" / "tiny" / "results.json"
    saved = json.loads(results.read_text())
    results.write_text(json.dumps({k: v for k, v in saved.items() if k != "oracle"}))
    suite.evaluate_suite([tiny], [str(robot)], tmp_path / "out", protocol)
    assert ran == ["tiny", "tiny"] and "its results lack the oracle's row" in capsys.readouterr().out
