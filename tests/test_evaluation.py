"""The test protocol: metrics of scripted runs, the JSON schema, did-not-finish, the oracle's tour,
a world by path, trained checkpoints, and clear errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from cleannav.checkpoints import CheckpointError
from cleannav.device import describe_cpu
from cleannav.evaluation.policies import ScriptedPolicy, make_policy
from cleannav.evaluation.protocol import Protocol, StuckRule, averages, evaluate, run_episode
from cleannav.navigation.planner import Planner, plan_tour, tour_length
from envs import Camera, CleaningEnv, Rules, load_world, parse_world
from tests.conftest import TINY_IMAGE
from tests.recipe_runner import run_here, run_recipes
from tests.test_d3qn import config
from tests.walked_dijkstra import walked_dijkstra

ROOT = Path(__file__).resolve().parents[1]
RUN_KEYS = {"steps", "bumps", "finished", "sim_seconds", "wall_seconds", "dirt_visited", "dirt_total"}


class Straight(ScriptedPolicy):
    def __call__(self, td):
        return self._set(td, 4)


def test_scripted_run_that_finishes(write_world, tiny_raw):
    tiny_raw["dirt"] = [[0.75, 0.25]]
    env = CleaningEnv(write_world(tiny_raw), Camera(rgb=False), Rules(mode="eval"))
    row = run_episode(env, Straight(), 1000)
    assert (row["steps"], row["bumps"], row["finished"], row["dirt_visited"]) == (4, 0, True, 1)
    assert row["sim_seconds"] == pytest.approx(0.8) and row["visit_steps"] == [4]


def test_scripted_run_that_does_not_finish(tiny_path):
    env = CleaningEnv(tiny_path, Camera(rgb=False), Rules(mode="eval"))
    row = run_episode(env, Straight(), 30)
    # 22 free steps, then 8 pressed against the wall: one bump event, 8 contact steps
    assert (row["steps"], row["bumps"], row["contact_steps"], row["outcome"]) == (30, 1, 8, "did not finish")
    assert len(row["bump_xy"]) == 1
    table = averages([row, {**row, "finished": True, "outcome": "finished", "steps": 10, "sim_seconds": 2.0}])
    assert table["finished"] == 1 and table["steps"] == 10 and table["bumps"] == 1 and table["contact_steps"] == 8


def test_the_stuck_rule_ends_a_frozen_run(tiny_path):
    from cleannav.evaluation.protocol import StuckRule

    env = CleaningEnv(tiny_path, Camera(rgb=False), Rules(mode="eval"))
    row = run_episode(env, Straight(), 5000, StuckRule(steps=50, distance=0.3))
    # it stops moving at step 22 (x = 1.76); 50 steps later it has stayed within 0.3 m and visited nothing
    assert (row["outcome"], row["finished"]) == ("stuck", False) and 50 <= row["steps"] <= 22 + 50
    assert run_episode(env, Straight(), 300, StuckRule(steps=0))["outcome"] == "did not finish"


class Circler(ScriptedPolicy):
    """Slow and hard left: a circle of v / w = 0.2 / (pi / 6) = 0.38 m radius, 0.76 m across."""

    def __call__(self, td):
        return self._set(td, 1 if float(td["velocity"][0]) > 0.3 else 2)


def test_the_stuck_rule_ends_a_robot_circling_on_the_spot(tiny_path):
    from cleannav.evaluation.protocol import StuckRule

    env = CleaningEnv(tiny_path, Camera(rgb=False), Rules(mode="eval"))
    row = run_episode(env, Circler(), 1000, StuckRule(steps=100, distance=1.0))
    assert row["outcome"] == "stuck" and row["steps"] == 100 and row["bumps"] == 0  # never 1 m from its start
    # the 0.76 m circle does not fit within 0.3 m of one point: the run goes to the cap
    assert run_episode(env, Circler(), 1000, StuckRule(steps=100, distance=0.3))["outcome"] == "did not finish"


class WideCircler(ScriptedPolicy):
    """Fast and hard left: a circle of 0.4 / (pi / 6) = 0.76 m radius, 1.53 m across."""

    def __call__(self, td):
        return self._set(td, 2)


def test_the_stuck_rule_ends_a_wider_circle_within_its_distance_of_one_point(write_world, tiny_raw):
    """A trained robot seen circling 1.1 m across: within 1 m of the circle's middle, though never of one of its
    own earlier positions for long."""
    from cleannav.evaluation.protocol import StuckRule

    tiny_raw["obstacles"] = []
    env = CleaningEnv(write_world(tiny_raw), Camera(rgb=False), Rules(mode="eval"))
    row = run_episode(env, WideCircler(), 1000, StuckRule(steps=100, distance=1.0))
    assert row["outcome"] == "stuck" and row["bumps"] == 0 and row["steps"] == 100
    assert run_episode(env, WideCircler(), 400, StuckRule(steps=100, distance=0.7))["outcome"] == "did not finish"


def test_results_schema_and_files(tiny_path, tmp_path):
    results = evaluate(load_world(tiny_path), ["random", "bump_turn", "oracle"], tmp_path, Protocol(2, 3000))
    on_disk = json.loads((tmp_path / "results.json").read_text())
    assert set(on_disk) == {"random", "bump_turn", "oracle"}
    for result in on_disk.values():
        assert len(result["runs"]) == 2 and all(RUN_KEYS <= set(run) for run in result["runs"])
        assert {"steps", "bumps", "finished", "sim_seconds"} <= set(result["averages"])
        assert all(Path(run["route_map"]).exists() for run in result["runs"])
        assert result["machine"] == describe_cpu()  # the machine of the wall times
    assert "| oracle |" in (tmp_path / "table.md").read_text()
    assert (tmp_path / "coverage.png").stat().st_size > 0
    assert results["oracle"]["averages"]["finished"] == 2


def test_the_contact_model_reaches_every_run(tiny_path, tmp_path):
    """`contact=slide` changes where bump_turn's presses leave it, so its runs; results.json names the model."""
    world = load_world(tiny_path)
    stop = evaluate(world, ["bump_turn"], tmp_path / "stop", Protocol(2, 3000))["bump_turn"]
    slide = evaluate(world, ["bump_turn"], tmp_path / "slide", Protocol(2, 3000, contact="slide"))["bump_turn"]
    assert (stop["contact"], slide["contact"]) == ("stop", "slide")
    assert [(r["steps"], r["contact_steps"]) for r in stop["runs"]] != [
        (r["steps"], r["contact_steps"]) for r in slide["runs"]
    ]


def test_oracle_tour_against_a_hand_computed_shortest_tour():
    world = parse_world(
        {
            "size": 6.0,
            "start": {"x": 0.0, "y": 0.0, "yaw": 0.0},
            "obstacles": [],
            "dirt": [[0.75, 0.25], [-1.25, 0.25], [1.75, 0.25]],
        }
    )
    points = np.concatenate([[[0.0, 0.0]], world.dirt_centers])
    matrix = Planner(world).distance_matrix(points)
    order = plan_tour(matrix)
    # nearest neighbour would go 0.75 -> 1.75 -> -1.25 (about 4.79 m); the shortest goes west first
    assert order == [2, 1, 3]
    hand = np.hypot(1.25, 0.25) + 2.0 + 1.0
    assert tour_length(order, matrix) == pytest.approx(hand, rel=0.05)
    env = CleaningEnv(world, Camera(rgb=False), Rules(mode="eval"))
    policy = make_policy("oracle")
    policy.reset(0, env)
    row = run_episode(env, policy, 2000)
    assert row["finished"] and row["bumps"] == 0


def test_evaluate_recipe_takes_a_world_by_path(tiny_path, tmp_path):
    out = run_here(
        "evaluate",
        f"world={tiny_path}",
        "policies=[random,oracle]",
        "runs=1",
        "max_steps=2000",
        f"out={tmp_path}",
        "logger.backend=csv",
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "| random |" in out.stdout and (tmp_path / "routes" / "oracle_run1.png").exists()
    assert list((tmp_path / "csv").rglob("*.csv")) and list((tmp_path / "logged" / "images").glob("*coverage*"))


def test_unknown_policy_and_missing_checkpoint_are_clear(tmp_path):
    with pytest.raises(ValueError, match=r"policies\[1\]: unknown policy 'roomba'"):
        make_policy("roomba", 1)
    with pytest.raises(CheckpointError, match="nope.pt: checkpoint not found"):
        make_policy(str(tmp_path / "nope.pt"))


def test_a_trained_checkpoint_acts_through_its_perception_stack(tiny_path, tmp_path):
    from cleannav.d3qn.training import train_d3qn

    cfg = config(
        "perception=ground_truth",
        f"world={tiny_path}",
        f"out={tmp_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "episodes=2",
        "random_episodes=1",
        "eval.every=0",
        "checkpoint.every=1",
        "model.views=[dirt]",
        "max_episode_steps=30",
    )
    train_d3qn(cfg)
    torch.manual_seed(0)
    results = evaluate(load_world(tiny_path), [str(tmp_path / "checkpoint.pt")], tmp_path / "eval", Protocol(1, 25))
    run = results[tmp_path.name]["runs"][0]
    assert run["steps"] <= 25 and run["dirt_total"] == 2
    import shutil

    (tmp_path / "a").mkdir()
    for name in ("x.pt", "y.pt"):  # two checkpoints in one folder: one row each
        shutil.copy(tmp_path / "checkpoint.pt", tmp_path / "a" / name)
    both = evaluate(
        load_world(tiny_path),
        [str(tmp_path / "a" / "x.pt"), str(tmp_path / "a" / "y.pt")],
        tmp_path / "eval2",
        Protocol(1, 5),
    )
    assert list(both) == ["x", "y"]


def test_oracle_planner_in_a_crowded_or_impossible_room():
    from envs import World
    from envs.world import Start

    snug = World("snug", 0.5, 0.5, Start(0.0, 0.0, 0.0), (), ())  # no cell keeps the margin, some fit the robot
    planner = Planner(snug)
    assert planner.space.free.any()
    assert planner.path((0.0, 0.0), (0.05, 0.05)).shape[1] == 2
    with pytest.raises(ValueError, match=r"world 'tight' .*no free floor where the robot \(radius 0.18 m\) fits"):
        Planner(World("tight", 0.3, 0.3, Start(0.0, 0.0, 0.0), (), ()))


def test_row_names_are_unique():
    from cleannav.evaluation.rows import row_names

    assert row_names(["a/x.pt", "a/y.pt", "runs/t2/checkpoint.pt", "other/t2/checkpoint.pt", "random", "random"]) == [
        "x",
        "y",
        "t2",
        "t2-2",
        "random",
        "random-2",
    ]


def test_bad_runs_and_unbracketed_policies_in_the_recipe(tiny_path, tmp_path):
    common = [f"world={tiny_path}", "max_steps=50"]
    cases = [("evaluate", [*common, f"out={tmp_path / runs}", f"runs={runs}"]) for runs in ("0", "-1")]
    *bad, one = run_recipes([*cases, ("evaluate", [*common, f"out={tmp_path / 'one'}", "policies=random", "runs=1"])])
    for runs, run in zip(("0", "-1"), bad):
        assert run["returncode"] != 0
        assert f"evaluate.yaml (with its overrides): runs must be an integer >= 1, got {runs}" in run["stderr"]
        assert not (tmp_path / runs).exists()
    assert one["returncode"] == 0, one["stderr"][-2000:]
    assert list(json.loads((tmp_path / "one" / "results.json").read_text())) == ["random"]


def test_out_is_checked_before_any_run_and_stale_route_maps_go(tiny_path, tmp_path, read_only_dir):
    world = load_world(tiny_path)
    with pytest.raises(ValueError, match=rf"out: cannot write into {read_only_dir}/eval"):
        evaluate(world, ["random"], read_only_dir / "eval", Protocol(1, 20))
    (tmp_path / "routes").mkdir()
    (tmp_path / "routes" / "old_policy_run3.png").write_bytes(b"from an earlier evaluation")
    evaluate(world, ["random"], tmp_path, Protocol(1, 20))
    assert sorted(p.name for p in (tmp_path / "routes").iterdir()) == ["random_run1.png"]


def test_a_checkpoint_with_wrong_content_names_the_field(tmp_path):
    from cleannav.checkpoints import save_checkpoint

    path = save_checkpoint(tmp_path / "x.pt", {"kind": "d3qni2", "actor": {}, "config": {"image": {"width": 160}}})
    with pytest.raises(CheckpointError, match=r"x\.pt: field 'config\.perception\.name' is missing"):
        make_policy(str(path))


def test_the_turn_reflex_frees_a_network_that_presses_on(tiny_path, tmp_path):
    """A network that always drives straight presses on at the wall (step 22); with `reflex="turn"` each bumper
    press hands the wheels to bump_turn's turn, after which the network drives again; with `reflex="explore"` its
    action goes through `MapGuard` too (the hook in `CheckpointPolicy`)."""
    from cleannav.d3qn.training import train_d3qn
    from cleannav.evaluation.protocol import Variants

    cfg = config(
        "perception=ground_truth",
        f"world={tiny_path}",
        f"out={tmp_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "episodes=1",
        "random_episodes=1",
        "eval.every=0",
        "max_episode_steps=10",
    )
    train_d3qn(cfg)
    policy = make_policy(str(tmp_path / "checkpoint.pt"))
    env = policy.make_env(load_world(tiny_path), 60)
    policy.actor = lambda td: td.set("action", torch.tensor(4))  # straight ahead, whatever it sees
    rows = {}
    for reflex in ("none", "turn", "explore"):
        policy.reflex = reflex
        policy.reset(0, env)
        rows[reflex] = run_episode(env, policy, 60)
    assert (rows["none"]["bumps"], rows["none"]["contact_steps"]) == (1, 38)
    # it turns away, leaves the wall and meets the next one: more presses, far fewer steps pressed
    assert rows["turn"]["bumps"] >= 2 and rows["turn"]["contact_steps"] <= 20
    # with `explore` the map guard, from the wall its depth mapped, swaps the straight action before the wall
    assert (rows["explore"]["bumps"], rows["explore"]["contact_steps"]) == (0, 0)
    with pytest.raises(ValueError, match="reflexes: unknown reflex 'wiggle'"):
        Variants(reflexes=("wiggle",))
    results = evaluate(
        load_world(tiny_path),
        [str(tmp_path / "checkpoint.pt")],
        tmp_path / "eval",
        Protocol(1, 5),
        Variants(reflexes=("none", "turn")),
    )
    assert list(results) == [tmp_path.name, f"{tmp_path.name} reflex=turn"]
    assert [r["reflex"] for r in results.values()] == ["none", "turn"]


def test_a_trained_robot_runs_with_ground_truth_in_place_of_its_fcrno2(trained_run, tmp_path):
    """`perceptions=[own, ground_truth]`: a row each; the second hands the simulator's depth and dirt to the same
    Q-network, its stacks those a ground-truth robot's chain makes; a camera of another size is a clear error."""
    from torchrl.envs import TransformedEnv

    from cleannav.evaluation.protocol import Variants
    from cleannav.perception import FCRNO2Perception, perception_transforms

    world, spec = load_world(trained_run / "tiny.yaml"), str(trained_run / "d3qn" / "checkpoint.pt")
    with pytest.raises(ValueError, match="perceptions: unknown perception 'lidar'"):
        Variants(perceptions=("lidar",))
    results = evaluate(world, [spec], tmp_path / "eval", Protocol(1, 5), Variants(perceptions=("own", "ground_truth")))
    assert list(results) == ["d3qn", "d3qn perception=ground_truth"]
    assert [r["perception"] for r in results.values()] == ["own", "ground_truth"]
    policy = make_policy(spec)
    env = policy.make_env(world, 5, perception="ground_truth")
    assert not any(isinstance(t, FCRNO2Perception) for t in env.transform)
    truth = TransformedEnv(
        CleaningEnv(world, Camera(TINY_IMAGE[1], TINY_IMAGE[0], depth_gt=True, dirt_gt=True), Rules(mode="eval")),
        perception_transforms("ground_truth", image_size=TINY_IMAGE),
    )
    seen, expected = env.reset(), truth.reset()
    for key in ("depth_stack", "dirt_stack"):
        assert torch.equal(seen[key], expected[key]), key
    policy.cfg.image.width, policy.cfg.image.height = 96, 64
    with pytest.raises(
        ValueError,
        match=r"perceptions: ground_truth hands on 96 x 64 images \(the camera's\), but "
        r".*checkpoint\.pt's Q-network reads 80 x 64 \(fcrno2's\)",
    ):
        policy.make_env(world, 5, perception="ground_truth")


POOL_SCRIPT = """
import time
from cleannav.processes import worker_pool
with worker_pool(2) as pool:
    busy = [pool.submit(time.sleep, 120) for _ in range(2)]
    time.sleep(0.5)
    while len(pool._processes) < 2:
        time.sleep(0.1)
    print(*pool._processes, flush=True)
    time.sleep(120)
"""
"""A parent whose pool (`run_pool`'s kind, without the evaluation it imports) is busy with two long tasks."""


def test_pool_workers_busy_with_a_task_exit_when_their_parent_is_killed():
    """A parent killed by SIGKILL (no clean-up) leaves its busy workers; they notice within seconds and exit."""
    import signal

    parent = subprocess.Popen([sys.executable, "-c", POOL_SCRIPT], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        workers = [int(pid) for pid in parent.stdout.readline().split()]
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    assert len(workers) == 2

    def alive(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"

    deadline = time.monotonic() + 60
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(alive(pid) for pid in workers)


def test_runs_on_a_pool_are_the_runs_of_one_process(tiny_path, tmp_path, trained_run):
    """Two pool workers run the same runs as this process does, step for step, recording included."""
    from cleannav.evaluation.protocol import Variants, run_pool

    checkpoint = str(trained_run / "d3qn" / "checkpoint.pt")
    world = load_world(trained_run / "tiny.yaml")

    class Recorder:
        steps, rollouts = 5, {}

        def __call__(self, name, rollout):
            self.rollouts[name] = rollout

    results = {}
    for workers in (1, 2):
        recorder = Recorder()
        with run_pool(workers) as pool:
            results[workers] = evaluate(
                world,
                [checkpoint, "random", "bump_turn"],
                tmp_path / str(workers),
                Protocol(2, 40),
                Variants(reflexes=("none", "walk")),
                recorder=recorder,
                pool=pool,
            )
        assert list(recorder.rollouts) == ["d3qn", "d3qn reflex=walk"]
        assert recorder.rollouts["d3qn"]["next", "pixels"].shape[0] == 5
    keys = ("steps", "bumps", "contact_steps", "outcome", "dirt_visited", "visit_steps")
    for name in results[1]:
        assert [{k: r[k] for k in keys} for r in results[1][name]["runs"]] == [
            {k: r[k] for k in keys} for r in results[2][name]["runs"]
        ]
    with pytest.raises(ValueError, match="workers: need at least 1"):
        run_pool(0)


@pytest.mark.parametrize("reflex", ["shield", "explore"])
def test_a_reflex_that_reads_depth_is_refused_for_a_network_without_the_depth_view(reflex):
    policy = make_policy(str(ROOT / "pretrained" / "table1_2.pt"))
    policy.cfg.model.views = ["dirt"]  # configuration #8's views
    policy.reflex = reflex
    with pytest.raises(
        ValueError,
        match=rf"reflexes: {reflex} reads the depth view, which .*table1_2\.pt's "
        r"Q-network does not see \(its views: dirt\)",
    ):
        policy.reset(0, None)


GENERALIST = str(ROOT / "pretrained" / "generalist.pt")


def test_each_policy_runs_the_variants_it_takes_and_a_spec_may_pin_its_own():
    from cleannav.evaluation.rows import Variants, policy_rows

    rows = policy_rows(
        [GENERALIST, "random reflex=explore", "dirt_seeker", "bump_turn", "oracle", f"{GENERALIST} eps=0.05"],
        Variants(reflexes=("none", "explore"), perceptions=("own", "ground_truth")),
    )
    assert [row.name for row in rows] == [
        "generalist",
        "generalist perception=ground_truth",
        "generalist reflex=explore",
        "generalist reflex=explore perception=ground_truth",
        "random reflex=explore",
        "dirt_seeker",
        "dirt_seeker perception=ground_truth",
        "dirt_seeker reflex=explore",
        "dirt_seeker reflex=explore perception=ground_truth",
        "bump_turn",
        "oracle",
        "generalist eps=0.05",
        "generalist eps=0.05 perception=ground_truth",
        "generalist eps=0.05 reflex=explore",
        "generalist eps=0.05 reflex=explore perception=ground_truth",
    ]
    assert {row.spec for row in rows} == {GENERALIST, "random", "dirt_seeker", "bump_turn", "oracle"}


@pytest.mark.parametrize(
    "spec, message",
    [
        ("random eps=0.05", r"policies\[0\]: random takes no eps= setting"),
        ("oracle reflex=explore", r"policies\[0\]: oracle takes no reflex= setting"),
        ("random colour=red", r"policies\[0\]: 'colour=red' is not a setting \(after the policy: eps=, reflex="),
        ("random reflex=fly", r"policies\[0\]: unknown reflex 'fly' \(known: none, turn"),
        ("dirt_seeker perception=xray", r"policies\[0\]: unknown perception 'xray'"),
        (f"{GENERALIST} eps=2", r"policies\[0\]: eps=2 is not a rate in \[0, 1\]"),
    ],
)
def test_a_pinned_setting_a_policy_cannot_take_is_refused_naming_the_entry(spec, message):
    from cleannav.evaluation.rows import policy_rows

    with pytest.raises(ValueError, match=message):
        policy_rows([spec])


def test_a_row_asked_for_twice_is_refused():
    from cleannav.evaluation.rows import Variants, policy_rows

    with pytest.raises(ValueError, match=r"policies: row 'random reflex=explore' comes twice"):
        policy_rows(["random", "random reflex=explore"], Variants(reflexes=("explore",)))


def test_scripted_policies_run_the_reflexes_on_the_eyes_perception_and_say_who_drove(tiny_path, tmp_path):
    """dirt_seeker and random with `explore` see through the generalist's FCRNO2; every run's shares of who chose the
    actions add up to 1 and name the policy and the reflexes that took the wheels; random alone stays blind."""
    from cleannav.evaluation.protocol import Variants

    world = load_world(tiny_path)
    results = evaluate(
        world,
        ["dirt_seeker", "random reflex=explore", "random reflex=none"],
        tmp_path,
        Protocol(1, 40),
        Variants(reflexes=("none", "explore")),
    )
    assert list(results) == ["dirt_seeker", "dirt_seeker reflex=explore", "random reflex=explore", "random"]
    for name, result in results.items():
        shares = result["runs"][0]["who_drove"]
        assert sum(shares.values()) == pytest.approx(1.0), name
    assert set(results["dirt_seeker"]["runs"][0]["who_drove"]) == {"dirt_seeker"}
    assert set(results["random"]["runs"][0]["who_drove"]) == {"random"}
    # in 40 steps of the tiny world the explorer takes over while no dirt shows, and the guard vetoes some actions
    for name, own in (("dirt_seeker reflex=explore", "dirt_seeker"), ("random reflex=explore", "random")):
        shares = results[name]["runs"][0]["who_drove"]
        assert set(shares) == {own, "FrontierExplorer", "MapGuard"} and shares[own] > 0.5, (name, shares)
    assert results["dirt_seeker reflex=explore"]["reflex"] == "explore" and results["random"]["reflex"] == "none"


def test_a_reflex_whose_views_the_eyes_lack_is_refused_before_anything_is_written(monkeypatch, tiny_path, tmp_path):
    from cleannav.evaluation.protocol import Variants
    from cleannav.navigation import registry

    blind = registry.Reflex("reads a view no FCRNO2 predicts", registry.REFLEXES["turn"].build, ("bumper",))
    monkeypatch.setitem(registry.REFLEXES, "feel", blind)
    with pytest.raises(ValueError, match=r"reflexes: feel reads the bumper view, which .*generalist\.pt's FCRNO2"):
        evaluate(load_world(tiny_path), ["random"], tmp_path / "out", Protocol(1, 5), Variants(reflexes=("feel",)))
    assert not (tmp_path / "out").exists()


def test_runs_side_by_side_are_the_runs_alone(tiny_path, tmp_path, trained_run):
    """A row's runs stepped together in one process (`lockstep`) are the runs alone, step for step: the scripted
    policies' exactly, a trained robot's (its FCRNO2 and Q-network one batch a step) here too; a run that ends first
    stops counting while the others go on, and the first run is filmed."""
    checkpoint = str(trained_run / "d3qn" / "checkpoint.pt")
    world = load_world(trained_run / "tiny.yaml")
    results = {}
    for lockstep in (1, 0):
        rollouts = {}

        class Recorder:
            steps = 5

            def __call__(self, name, rollout):
                rollouts[name] = rollout

        results[lockstep] = evaluate(
            world,
            [f"{checkpoint} reflex=walk", "random reflex=explore", "oracle"],
            tmp_path / str(lockstep),
            Protocol(
                3, 100, stuck=StuckRule(25, 0.5), eyes=str(trained_run / "fcrno2" / "checkpoint.pt"), lockstep=lockstep
            ),
            recorder=Recorder(),
        )
        assert list(rollouts) == ["d3qn reflex=walk"] and rollouts["d3qn reflex=walk"]["next", "pixels"].shape[0] == 5
    keys = ("steps", "bumps", "contact_steps", "outcome", "dirt_visited", "visit_steps", "who_drove")
    for name in results[1]:
        alone = [{k: r[k] for k in keys} for r in results[1][name]["runs"]]
        assert [{k: r[k] for k in keys} for r in results[0][name]["runs"]] == alone, name
    # the stuck rule ends random's runs at different steps: one stops counting while another goes on
    assert len({r["steps"] for r in results[0]["random reflex=explore"]["runs"]}) >= 2


def test_a_sweep_jobs_saved_evaluation_is_reused_only_while_its_world_checkpoint_and_code_are_the_same(
    tmp_path, trained_run, monkeypatch
):
    import shutil

    import cleannav.evaluation.aggregate as aggregate
    from envs.world import world_to_dict

    job_folder = tmp_path / "seed=0"
    job_folder.mkdir()
    shutil.copy(trained_run / "d3qn" / "checkpoint.pt", job_folder / "checkpoint.pt")
    job = aggregate.SweepJob(job_folder, {"seed": "0"}, 0, [])
    world = load_world(trained_run / "tiny.yaml")
    ran = []
    real = aggregate.evaluate
    monkeypatch.setattr(aggregate, "evaluate", lambda w, *a, **k: ran.append(w.name) or real(w, *a, **k))
    protocol = Protocol(1, 3)
    aggregate.evaluate_job(job, world, protocol)
    aggregate.evaluate_job(job, world, protocol)
    assert len(ran) == 1  # read back
    moved = parse_world({**world_to_dict(world), "dirt": [[0.75, 0.25]]})  # the same name, other dirt
    aggregate.evaluate_job(job, moved, protocol)
    assert len(ran) == 2
    state = torch.load(job_folder / "checkpoint.pt", weights_only=True)
    state["counters"]["episodes"] += 1  # a resumed run saved over it
    torch.save(state, job_folder / "checkpoint.pt")
    aggregate.evaluate_job(job, moved, protocol)
    assert len(ran) == 3


def test_aggregate_refuses_job_folders_without_a_checkpoint_unless_allowed_and_leaves_foreign_folders_out(
    tmp_path, trained_run, capsys
):
    import shutil

    from cleannav.evaluation.aggregate import sweep_jobs

    sweep = tmp_path / "sweep"
    for job in ("seed=0", "seed=1"):
        (sweep / job).mkdir(parents=True)
    shutil.copy(trained_run / "d3qn" / "checkpoint.pt", sweep / "seed=0" / "checkpoint.pt")
    (sweep / "notes").mkdir()  # no key=value: not a job
    with pytest.raises(
        ValueError, match=r"sweep: 1 job folder of .* hold no checkpoint\.pt \(seed=1\); .*allow_missing"
    ):
        sweep_jobs(sweep)
    jobs, missing = sweep_jobs(sweep, allow_missing=True)
    assert [j.folder.name for j in jobs] == ["seed=0"] and missing == ["seed=1"]
    assert "notes is not a job folder (its name holds no key=value); left out" in capsys.readouterr().out


def test_a_corrupt_saved_evaluation_of_a_job_is_run_again_naming_the_file(tmp_path, trained_run, capsys):
    import shutil

    import cleannav.evaluation.aggregate as aggregate

    folder = tmp_path / "seed=0"
    folder.mkdir()
    shutil.copy(trained_run / "d3qn" / "checkpoint.pt", folder / "checkpoint.pt")
    job, world = aggregate.SweepJob(folder, {"seed": "0"}, 0, []), load_world(trained_run / "tiny.yaml")
    first = [run["steps"] for run in aggregate.evaluate_job(job, world, Protocol(1, 3))]
    for name, broken in (("results.json", ""), ("results.json", "{not json"), ("protocol.json", "")):
        (folder / "eval" / name).write_text(broken)
        assert [run["steps"] for run in aggregate.evaluate_job(job, world, Protocol(1, 3))] == first
        assert f"{name}: unreadable" in capsys.readouterr().out


def test_a_failed_evaluation_keeps_the_last_ones_route_maps_and_results_whole(tiny_path, tmp_path, trained_run):
    from cleannav.checkpoints import save_checkpoint

    world = load_world(tiny_path)
    evaluate(world, ["random"], tmp_path, Protocol(1, 5))
    before = {p.name: p.read_bytes() for p in (tmp_path / "routes").iterdir()}
    results = (tmp_path / "results.json").read_text()
    state = torch.load(trained_run / "d3qn" / "checkpoint.pt", weights_only=True)
    name = next(k for k, v in state["actor"].items() if v.ndim == 2)
    state["actor"][name] = state["actor"][name][:, :-1]
    bad = save_checkpoint(tmp_path / "bad.pt", state)
    with pytest.raises(CheckpointError, match=r"bad\.pt: field 'actor' does not fit its config"):
        evaluate(world, ["random", str(bad)], tmp_path, Protocol(1, 5))
    assert {p.name: p.read_bytes() for p in (tmp_path / "routes").iterdir()} == before
    assert (tmp_path / "results.json").read_text() == results


def _tour_by_every_neighbour(matrix: np.ndarray) -> list[int]:
    """The tour search written out in full: nearest neighbour, then take the first of every 2-opt reversal and every
    relocation (in that order) that shortens the whole tour, re-summed, by more than 1e-9, until none does."""
    left, order, here = set(range(1, len(matrix))), [], 0
    while left:
        here = min(left, key=lambda j: matrix[here, j])
        order.append(here)
        left.remove(here)

    def neighbours(order):
        for i in range(len(order) - 1):
            for j in range(i + 1, len(order)):
                yield order[:i] + order[i : j + 1][::-1] + order[j + 1 :]
        for i in range(len(order)):
            rest = order[:i] + order[i + 1 :]
            for j in range(len(order)):
                if j != i:
                    yield rest[:j] + [order[i]] + rest[j:]

    best, improved = tour_length(order, matrix), True
    while improved:
        improved = False
        for candidate in neighbours(order):
            if tour_length(candidate, matrix) < best - 1e-9:
                order, best, improved = candidate, tour_length(candidate, matrix), True
                break
    return order


def test_the_scored_tour_moves_take_the_tour_that_trying_every_neighbour_takes():
    rng = np.random.default_rng(0)
    for n in (2, 3, 5, 9, 14, 20):
        for _ in range(8):
            points = rng.uniform(0, 10, (n, 2))
            matrix = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
            matrix *= rng.uniform(1.0, 1.3, matrix.shape)  # not a metric, not symmetric: every move is tried
            assert plan_tour(matrix) == _tour_by_every_neighbour(matrix)


def test_the_grid_graphs_distances_are_the_walked_dijkstras(tiny_path):
    world = load_world("test")
    planner = Planner(world)
    points = np.concatenate([[[world.start.x, world.start.y]], world.dirt_centers])
    matrix = planner.distance_matrix(points)
    for i in (0, 3, 7):
        walked, _ = walked_dijkstra(planner, *points[i])
        cells = [planner._nearest_free(x, y) for x, y in points]
        assert np.allclose(matrix[i], [walked[c] for c in cells], rtol=0, atol=1e-9)
