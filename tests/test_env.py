"""`CleaningEnv`: specs, motion, bumps in both modes, dirt, ground truth, seeding, ParallelEnv, close."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pybullet as p
import pytest
import torch
from torchrl.envs import ParallelEnv
from torchrl.envs.utils import check_env_specs

from envs import Camera, CleaningEnv, LayoutSchedule, Rules, load_world, parse_world
from tests.conftest import FORKSERVER

W, H = 32, 24
STRAIGHT, SLOW, LEFT = 4, 1, 2


def make(world, **kwargs) -> CleaningEnv:
    """The env at the tests' small size, its `Camera` and `Rules` fields given by keyword, the rest as they are."""
    camera = {k: kwargs.pop(k) for k in ("rgb", "depth_gt", "dirt_gt") if k in kwargs}
    rules = {f.name: kwargs.pop(f.name) for f in dataclasses.fields(Rules) if f.name in kwargs}
    return CleaningEnv(world, Camera(W, H, **camera), Rules(**rules), **kwargs)


def drive(env: CleaningEnv, actions: list[int]):
    """Step the env through `actions` from a reset; return the list of `next` tensordicts."""
    td = env.reset()
    out = []
    for a in actions:
        td["action"] = torch.tensor(a)
        td = env.step(td)
        out.append(td["next"])
        td = td["next"].clone()
        if bool(td["done"]):
            break
    return out


@pytest.mark.parametrize("mode", ["train", "eval"])
def test_check_env_specs(tiny_path, mode):
    env = make(tiny_path, mode=mode, depth_gt=True, dirt_gt=True)
    check_env_specs(env, seed=0)
    env.close()


def test_observation_keys_and_shapes(tiny_path):
    env = make(tiny_path)
    td = env.reset()
    assert td["pixels"].shape == (H, W, 3) and td["pixels"].dtype == torch.uint8
    assert "depth_gt" not in td.keys() and "dirt_gt" not in td.keys()
    assert td["pose"].shape == (3,) and td["dirt_left"].item() == 2 and td["bumps"].item() == 0
    assert env.action_spec.n == 7
    env.close()
    gt = make(tiny_path, rgb=False, depth_gt=True, dirt_gt=True).reset()
    assert "pixels" not in gt.keys()
    assert gt["depth_gt"].shape == (1, H, W) and gt["dirt_gt"].shape == (1, H, W)


def test_actions_persist_and_pose_integrates_exactly(tiny_path):
    env = make(tiny_path, rgb=False)
    steps = drive(env, [STRAIGHT, SLOW, LEFT])
    assert steps[0]["pose"].tolist() == pytest.approx([0.08, 0.0, 0.0], abs=1e-6)
    assert steps[1]["pose"].tolist() == pytest.approx([0.12, 0.0, 0.0], abs=1e-6)
    v, w = 0.2, math.pi / 6
    expected = [0.12 + v / w * math.sin(w * 0.2), v / w * (1 - math.cos(w * 0.2)), w * 0.2]
    assert steps[2]["pose"].tolist() == pytest.approx(expected, abs=1e-6)
    assert steps[2]["velocity"].tolist() == pytest.approx([v, w])


def test_bump_in_train_mode_terminates_with_minus_ten(tiny_path):
    env = make(tiny_path, rgb=False)
    steps = drive(env, [STRAIGHT] * 40)
    last = steps[-1]
    assert len(steps) == 23  # x = 0.08 k; the wall's inner face is at 2.0, the robot's radius 0.18
    assert last["reward"].item() == -10.0 and last["terminated"].item() and last["done"].item()
    assert last["pose"][0].item() == pytest.approx(0.08 * 22, abs=1e-5)
    assert last["bumps"].item() == 1


def test_bump_in_eval_mode_is_counted_and_the_episode_goes_on(tiny_path):
    env = make(tiny_path, mode="eval", rgb=False)
    steps = drive(env, [STRAIGHT] * 25)
    assert len(steps) == 25 and not steps[-1]["done"].item()
    assert [s["bumps"].item() for s in steps[21:]] == [0, 1, 1, 1]  # one press, held for 3 steps
    assert [s["contact_steps"].item() for s in steps[21:]] == [0, 1, 2, 3]
    assert steps[-1]["pose"][0].item() == pytest.approx(0.08 * 22, abs=1e-5)


def test_a_bump_is_the_start_of_a_contact(tiny_path, monkeypatch):
    """Pressing into a wall for 5 steps, leaving, and coming back for 2: 2 bumps, 7 contact steps."""
    env = make(tiny_path, mode="eval", rgb=False)
    contacts = [False] * 3 + [True] * 5 + [False] * 4 + [True] * 2 + [False]
    queue = list(contacts)
    monkeypatch.setattr(env.scene, "collides", lambda x, y: queue.pop(0))
    steps = drive(env, [STRAIGHT] * len(contacts))
    assert [s["bumps"].item() for s in steps] == [0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2]
    assert steps[-1]["contact_steps"].item() == 7
    assert [s["reward"].item() == -10 for s in steps] == contacts
    assert [s["contact"].item() for s in steps] == contacts  # the bumper: each contact step, as it happens


def test_bump_events_of_a_real_route_along_a_wall(tiny_path):
    """Into the east wall, turning along it, away and back: every run of contact steps is one bump."""
    env = make(tiny_path, mode="eval", rgb=False)
    steps = drive(env, [STRAIGHT] * 27 + [LEFT] * 30 + [STRAIGHT] * 5 + [LEFT] * 30 + [STRAIGHT] * 40)
    contact = [s["reward"].item() == -10 for s in steps]
    runs = sum(1 for k, c in enumerate(contact) if c and (k == 0 or not contact[k - 1]))
    assert runs >= 2 and steps[-1]["bumps"].item() == runs and steps[-1]["contact_steps"].item() == sum(contact)


@pytest.mark.parametrize("contact", ["stop", "slide"])
def test_the_contact_model_of_an_oblique_press_into_a_wall(write_world, tiny_raw, contact):
    """Heading 0.5 rad into the tiny world's east wall (the centre stops at x = 1.82): `stop` holds the robot
    where its last free step left it, `slide` puts it at the wall and moves it 0.08 sin 0.5 = 0.0384 m along it
    each contact step; either way one bump event and a contact step each step."""
    tiny_raw["obstacles"], tiny_raw["start"]["yaw"] = [], 0.5
    steps = drive(make(write_world(tiny_raw), mode="eval", rgb=False, contact=contact), [STRAIGHT] * 40)
    contact_at = [k for k, s in enumerate(steps) if s["contact"].item()]
    first = contact_at[0]
    assert contact_at == list(range(first, 40)) and steps[-1]["bumps"].item() == 1
    xs = np.array([s["pose"][0].item() for s in steps[first:]])
    ys = np.array([s["pose"][1].item() for s in steps[first - 1 :]])
    if contact == "stop":
        np.testing.assert_allclose(ys, ys[0], atol=1e-6)
        np.testing.assert_allclose(xs, xs[0], atol=1e-6)
    else:
        assert np.all((xs >= 1.815 - 1e-6) & (xs <= 1.82 + 1e-6))
        np.testing.assert_allclose(np.diff(ys[1:]), 0.08 * math.sin(0.5), atol=1e-5)


def test_contact_model_is_checked():
    with pytest.raises(ValueError, match="contact: expected one of"):
        CleaningEnv("tiny-does-not-matter", rules=Rules(contact="bounce"))


def test_bump_continue_goes_on_after_a_contact(tiny_path):
    env = make(tiny_path, rgb=False, bump="continue")
    steps = drive(env, [STRAIGHT] * 30)
    assert len(steps) == 30 and not any(s["done"].item() for s in steps)
    assert [s["reward"].item() for s in steps[22:25]] == [-10.0] * 3 and steps[-1]["bumps"].item() == 1


def test_a_training_episode_that_circles_ends_stuck_with_minus_ten(write_world, tiny_raw):
    """Slow and hard left: a 0.76 m circle; the stuck rule (50 steps within 1 m, no dirt) ends the episode on
    its 50th step with the collision's -10, terminated; without the rule, or in eval mode, it goes on."""
    from envs.stuck import StuckRule

    tiny_raw["obstacles"] = []
    world = write_world(tiny_raw)
    circle = [SLOW, LEFT] + [LEFT] * 200
    steps = drive(make(world, rgb=False, stuck=StuckRule(steps=50, distance=1.0)), circle)
    assert len(steps) == 50 and steps[-1]["terminated"].item() and steps[-1]["reward"].item() == -10.0
    assert all(s["reward"].item() > -10 for s in steps[:-1]) and steps[-1]["bumps"].item() == 0
    assert len(drive(make(world, rgb=False), circle)) == len(circle)
    assert len(drive(make(world, rgb=False, mode="eval", stuck=StuckRule(50)), circle)) == len(circle)


def test_random_starts_are_free_and_reachable(tiny_path):
    from envs.geometry import FreeSpace
    from envs.world import ROBOT_RADIUS

    env = make(tiny_path, rgb=False, random_starts=1.0, seed=3)
    space = FreeSpace(env.base_world, ROBOT_RADIUS)
    poses = [env.reset()["pose"].double().numpy() for _ in range(20)]
    assert len({(round(p[0], 3), round(p[1], 3)) for p in poses}) > 10
    assert all(space.can_reach(p[0], p[1]) and not env.scene.collides(p[0], p[1]) for p in poses)
    assert all(
        make(tiny_path, rgb=False, random_starts=1.0, mode="eval").reset()["pose"][:2].tolist() == [0, 0]
        for _ in range(2)
    )  # evaluation runs start at the world's start


def test_a_robot_pressed_to_a_wall_can_turn_free(tiny_path):
    env = make(tiny_path, mode="eval", rgb=False)
    steps = drive(env, [STRAIGHT] * 23 + [LEFT] * 40)
    assert steps[-1]["pose"][1].item() > 0.3  # it turned and drove off along the wall


def test_visiting_dirt_rewards_k_f_hides_it_and_finishing_terminates(write_world, tiny_raw):
    tiny_raw["dirt"] = [[0.75, 0.25]]
    env = make(write_world(tiny_raw), rgb=False)
    steps = drive(env, [STRAIGHT] * 10)
    assert len(steps) == 4  # the centre (0.75, 0.25) is within 0.5 m once x > 0.317
    assert steps[-1]["reward"].item() == pytest.approx(0.07 + 1.0)
    assert steps[-1]["dirt_left"].item() == 0 and steps[-1]["terminated"].item()
    assert steps[0]["reward"].item() == pytest.approx(0.14)  # closer: k_c * r_drive


def test_truncation_after_max_steps(tiny_path):
    env = make(tiny_path, rgb=False, max_steps=3)
    steps = drive(env, [LEFT] * 10)
    assert len(steps) == 3
    assert steps[-1]["truncated"].item() and not steps[-1]["terminated"].item()


def test_depth_truth_is_metric(tiny_path):
    env = make(tiny_path, rgb=False, depth_gt=True)
    depth = env.reset()["depth_gt"][0]
    assert depth[H // 2, W // 2].item() == pytest.approx(2.0, rel=0.02)  # the east wall's inner face
    assert depth.min().item() >= 0.0


def test_dirt_truth_shows_dirt_below_the_crop_and_nothing_above(write_world, tiny_raw):
    tiny_raw["dirt"] = [[1.25, 0.25]]
    env = CleaningEnv(write_world(tiny_raw), Camera(64, 48, dirt_gt=True))
    td = env.reset()
    dirt = td["dirt_gt"][0]
    assert dirt[: int(0.4 * 48)].abs().sum().item() == 0.0
    assert dirt.max().item() > 0.3
    rows = torch.nonzero(dirt > 0.3)[:, 0]
    assert rows.min().item() >= int(0.4 * 48)


def test_visited_dirt_disappears_from_the_camera(write_world, tiny_raw):
    tiny_raw["dirt"] = [[1.25, 0.25]]
    env = CleaningEnv(write_world(tiny_raw), Camera(64, 48))
    env.reset()
    pose = np.array([0.0, 0.0, 0.0])
    before, _ = env.scene.render(pose, depth=False)
    env.scene.show_dirt(0, False)
    after, _ = env.scene.render(pose, depth=False)
    assert np.abs(before.astype(int) - after.astype(int)).sum() > 0


def test_random_start_yaw_and_same_seed_same_rollout(write_world, tiny_raw):
    tiny_raw["start"]["yaw"] = "random"
    path = write_world(tiny_raw)

    def rollout(seed):
        env = make(path, mode="eval")
        torch.manual_seed(seed)
        env.set_seed(seed)
        out = env.rollout(30, break_when_any_done=False)
        env.close()
        return out

    a, b, c = rollout(1), rollout(1), rollout(2)
    assert torch.equal(a["next", "pixels"], b["next", "pixels"]) and torch.equal(a["action"], b["action"])
    assert torch.equal(a["next", "pose"], b["next", "pose"])
    assert a["pose"][0, 2].item() != c["pose"][0, 2].item()


def test_env_draws_layouts_from_its_schedule(tiny_path):
    env = make(tiny_path, rgb=False, layout=LayoutSchedule("random", warmup=1, every=1, n_min=2, n_max=4))
    env.set_seed(0)
    base = env.base_world.dirt
    env.reset()
    assert env.world.dirt == base
    env.reset()
    assert env.world.dirt != base and env.reset()["dirt_left"].item() == len(env.world.dirt)


def test_parallel_env_workers(tiny_path):
    env = ParallelEnv(2, functools.partial(CleaningEnv, tiny_path, Camera(W, H)), mp_start_method=FORKSERVER)
    try:
        env.set_seed(0)
        out = env.rollout(5, break_when_any_done=False)
        assert out["next", "pixels"].shape == (2, 5, H, W, 3)
    finally:
        env.close()


def test_close_disconnects(tiny_path):
    env = make(tiny_path)
    client = env.scene.client
    assert p.isConnected(client)
    env.close()
    assert not p.isConnected(client)


def test_a_dropped_env_frees_its_client(tiny_path):
    import gc

    clients = []
    for _ in range(5):
        env = make(tiny_path)
        env.reset()
        clients.append(env.scene.client)
    del env
    gc.collect()
    assert not any(p.isConnected(c) for c in clients)


def test_bad_arguments_are_clear(tiny_path):
    with pytest.raises(ValueError, match="mode: expected one of"):
        make(tiny_path, mode="test")
    with pytest.raises(ValueError, match="max_steps: must be at least 1"):
        make(tiny_path, max_steps=0)


def test_pybullet_and_floor_plan_agree_on_collisions(tiny_path):
    from envs.geometry import clearance
    from envs.world import ROBOT_RADIUS

    world = load_world(tiny_path)
    env = make(world, rgb=False)
    rng = np.random.default_rng(0)
    points = rng.uniform(-2.0, 2.0, size=(300, 2))
    gap = clearance(points, world.obstacles, world.size) - ROBOT_RADIUS
    sure = np.abs(gap) > 0.01
    hits = np.array([env.scene.collides(x, y) for x, y in points])
    assert np.array_equal(hits[sure], gap[sure] < 0)


def test_world_object_accepted(tiny_raw):
    env = make(parse_world(tiny_raw), rgb=False)
    assert env.reset()["dirt_left"].item() == 2
