"""The scripted reflexes (`cleannav.navigation.reflexes`) and the bumper turn in training, against hand computation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from cleannav.navigation.reflexes import BumperTurn, DepthShield, Wander
from cleannav.perception import ToBytes
from envs import load_world
from envs.robot import ACTIONS, DT, FAST, LEFT, RIGHT, SLOW, STRAIGHT
from envs.scene import Scene


def robot(contacts: int, v: float = 0.4, w: float = 0.0) -> TensorDict:
    return TensorDict({"contact_steps": torch.tensor([contacts]), "velocity": torch.tensor([v, w])})


def test_the_bumper_turn_sets_the_turn_then_the_slow_speed_for_its_drawn_angle():
    turn = BumperTurn(np.random.default_rng(3))
    draw = np.random.default_rng(3)
    angle, left = draw.uniform(math.pi / 4, math.pi), draw.random() < 0.5
    action, steps = (LEFT if left else RIGHT), int(math.ceil(angle / (ACTIONS[LEFT] * DT)))
    assert turn(robot(0)) is None  # no press
    assert turn(robot(1)) == action  # a press: the turn rate first
    assert turn(robot(2, w=ACTIONS[action])) == SLOW  # then the slow speed
    assert [turn(robot(2, v=0.2, w=ACTIONS[action])) for _ in range(steps - 2)] == [action] * (steps - 2)
    assert turn(robot(2, v=0.2, w=ACTIONS[action])) is None  # the angle is turned: the wheels are given back


def test_the_bumper_turn_acts_for_each_robot_of_a_batch_and_drops_a_turn_when_its_episode_starts_over():
    turn = BumperTurn(np.random.default_rng(0))
    velocity = np.array([[0.4, 0.0], [0.4, 0.0]])
    assert turn.actions(np.array([0, 0]), velocity).tolist() == [-1, -1]
    first = turn.actions(np.array([0, 1]), velocity)  # robot 1 pressed, robot 0 not
    assert first[0] == -1 and first[1] in (LEFT, RIGHT)
    assert turn.actions(np.array([0, 0]), velocity).tolist() == [-1, -1]  # robot 1's episode starts over
    alone = BumperTurn(np.random.default_rng(0))  # one robot gives the same turn as that robot in a batch
    assert alone(robot(0)) is None and alone(robot(1)) == first[1]


def test_the_bumper_reflex_in_training_overrides_the_policy_only_while_it_turns():
    from cleannav.d3qn.factories import BumperReflex

    straight = lambda td: td.set("action", torch.full(td.batch_size, STRAIGHT))  # noqa: E731
    straight.in_keys, straight.out_keys = [], ["action"]
    reflex = BumperReflex(straight, seed=0)
    td = TensorDict({"contact_steps": torch.tensor([[0], [0], [0]]), "velocity": torch.tensor([[0.4, 0.0]] * 3)}, [3])
    assert reflex(td)["action"].tolist() == [STRAIGHT] * 3
    td["contact_steps"] = torch.tensor([[0], [1], [0]])
    action = reflex(td)["action"]
    assert action.dtype == torch.int64 and action[0] == action[2] == STRAIGHT and int(action[1]) in (LEFT, RIGHT)


def facing_wall(tiny_path, x: float, y: float) -> torch.Tensor:
    """The tiny world's ground-truth depth as the Q-network gets it (uint8), facing +x from (x, y): its wall's
    inner face is at x = 2 m."""
    scene = Scene(load_world(tiny_path), 160, 128)
    _, depth = scene.render(np.array([x, y, 0.0]))
    return ToBytes(views=("depth",))._call(TensorDict({"depth": torch.from_numpy(depth)[None]}))["depth"]


@pytest.mark.parametrize("ahead, fires", [(0.6, True), (0.7, True), (0.9, False), (1.5, False)])
def test_the_depth_shield_fires_for_a_wall_closer_than_its_stop_distance(tiny_path, ahead, fires):
    """A wall `ahead` m in front of the camera: its pixels' z is `ahead` (to a 5.9 cm byte step); the floor below
    it is never flagged (it lies CAMERA_HEIGHT below the camera)."""
    shield = DepthShield((128, 160))
    depth = facing_wall(tiny_path, 2.0 - ahead, -0.3)
    nearest, _ = shield.obstacle_range(depth)
    assert float(nearest.min()) == pytest.approx(ahead, abs=0.06)
    td = TensorDict({"depth": depth, "velocity": torch.tensor([0.4, 0.0])})
    assert (shield(td) is not None) == fires


def test_the_depth_shield_turns_to_the_side_that_sees_farther_and_holds_until_clear(tiny_path):
    """A wall 0.7 m ahead and one 0.3 m to the right (y = -2, seen by the right half from 0.52 m on): it turns
    left, the rate first, then slows, and keeps the turn while anything ahead is closer than `clear`; a wall
    square ahead alone is a tie, which keeps the way the robot turns."""
    shield = DepthShield((128, 160))
    square = facing_wall(tiny_path, 1.4, -0.3)
    assert shield(TensorDict({"depth": square, "velocity": torch.tensor([0.4, ACTIONS[RIGHT]])})) == SLOW
    assert shield.turning == RIGHT
    shield.turning = None
    depth = facing_wall(tiny_path, 1.3, -1.7)
    assert shield(TensorDict({"depth": depth, "velocity": torch.tensor([0.4, 0.0])})) == LEFT
    assert shield(TensorDict({"depth": depth, "velocity": torch.tensor([0.4, ACTIONS[LEFT]])})) == SLOW
    farther = facing_wall(tiny_path, 2.0 - 0.9, -0.3)  # 0.9 m: past stop, inside clear, so the turn holds
    assert shield(TensorDict({"depth": farther, "velocity": torch.tensor([0.2, ACTIONS[LEFT]])})) == LEFT
    shield.turning = None
    assert shield(TensorDict({"depth": farther, "velocity": torch.tensor([0.2, 0.0])})) is None


def test_the_wander_reflex_walks_straight_after_its_patience_and_stops_on_dirt():
    def step(left: int, w: float = 0.5) -> TensorDict:
        return TensorDict({"dirt_left": torch.tensor([left]), "velocity": torch.tensor([0.2, w])})

    wander = Wander(patience=3, steps=2)
    assert [wander(step(5)) for _ in range(2)] == [None, None]
    assert wander(step(5)) == STRAIGHT  # 3 steps without dirt: its walk straightens the robot first
    assert wander(step(5, w=0.0)) == FAST  # then full speed, for its 2 steps
    assert [wander(step(5)) for _ in range(2)] == [None, None] and wander(step(5)) == STRAIGHT  # patience again
    assert wander(step(4)) is None  # a spot cleaned: the walk stops, patience starts over
    assert [wander(step(4)) for _ in range(2)] == [None, None] and wander(step(4)) == STRAIGHT
