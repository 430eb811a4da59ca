"""The view teacher against hand-made map views: where its carrot lies, which goal it takes first, how it turns
when pressed, and that its choice reads nothing but the step's views."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from cleannav.navigation.map_view import LAYERS
from cleannav.navigation.view_seeker import ViewSeeker, carrot_bearing, spot_cores
from envs.robot import ACTIONS, FAST, LEFT, RIGHT, SLOW, STRAIGHT
from modules.d3qn import MAP_CELLS, MAP_LAYERS


def open_floor() -> np.ndarray:
    """A view of seen floor everywhere and nothing else: row 0 ahead, column 0 to the left."""
    view = np.zeros((MAP_LAYERS, MAP_CELLS, MAP_CELLS), np.uint8)
    view[LAYERS.index("floor")] = 255
    return view


def put(view: np.ndarray, layer: str, rows: slice, cols: slice) -> np.ndarray:
    view[LAYERS.index(layer), rows, cols] = 255
    return view


def step(view: np.ndarray, v: float = 0.4, w: float = 0.0, contact: bool = False) -> TensorDict:
    return TensorDict(
        {"map_stack": torch.from_numpy(view), "velocity": torch.tensor([v, w]), "contact": torch.tensor([contact])}
    )


def test_the_carrot_lies_towards_the_nearest_frontier_ahead_or_to_the_left():
    ahead = put(open_floor(), "frontier", slice(10, 12), slice(30, 34))
    left = put(open_floor(), "frontier", slice(30, 34), slice(4, 6))
    assert abs(carrot_bearing(ahead)) < 0.3
    assert carrot_bearing(left) == pytest.approx(math.pi / 2, abs=0.3)


def test_the_path_goes_round_a_wall_by_its_gap():
    """A wall 3 rows ahead from the view's left edge to column 44, the gap right of it: the carrot lies to the right."""
    view = put(open_floor(), "frontier", slice(5, 7), slice(20, 44))
    put(view, "obstacle", slice(27, 28), slice(0, 45))
    assert carrot_bearing(view) < -0.3


def test_a_remembered_spot_comes_before_a_nearer_frontier():
    view = put(open_floor(), "frontier", slice(26, 28), slice(30, 34))  # 4 rows ahead
    put(view, "dirt", slice(50, 55), slice(29, 34))  # a spot's reach 18 rows behind
    assert abs(carrot_bearing(view)) > 2.5


def test_with_no_spot_or_frontier_it_goes_to_floor_its_body_has_not_covered():
    view = put(open_floor(), "trail", slice(0, MAP_CELLS), slice(0, 36))  # it has driven over the left half and more
    assert carrot_bearing(view) < -0.3


def test_with_no_goal_in_view_it_has_no_carrot_and_drives_straight_at_full_speed():
    covered = put(open_floor(), "trail", slice(0, MAP_CELLS), slice(0, MAP_CELLS))
    assert carrot_bearing(covered) is None
    assert ViewSeeker()(step(covered, 0.2, 0.0)) == FAST
    assert ViewSeeker()(step(covered, 0.4, ACTIONS[LEFT])) == STRAIGHT


def test_a_spots_middle_is_its_goal_not_the_edge_of_its_reach():
    dirt = np.zeros((MAP_CELLS, MAP_CELLS), bool)
    dirt[10:15, 20:25] = True  # a reach of 5 x 5 pixels: its middle pixel
    dirt[0:2, 40:45] = True  # a reach cut by the view's edge: kept whole
    cores = spot_cores(dirt)
    assert [tuple(rc) for rc in np.argwhere(cores[5:20, 15:30])] == [(7, 7)]
    assert cores[0:2, 40:45].all()


def test_it_pursues_the_carrot_by_the_wheel_command_in_force():
    left = put(open_floor(), "frontier", slice(30, 34), slice(4, 6))
    assert ViewSeeker()(step(left, 0.4, 0.0)) == SLOW  # a sharp turn ahead: slow first
    assert ViewSeeker()(step(left, 0.2, 0.0)) == LEFT


def test_pressed_on_an_obstacle_it_keeps_a_hard_turn_in_force_or_turns_to_the_carrots_side():
    right = put(open_floor(), "frontier", slice(30, 34), slice(58, 60))
    assert ViewSeeker()(step(right, 0.2, ACTIONS[LEFT], contact=True)) == LEFT  # already turning hard: on
    assert ViewSeeker()(step(right, 0.2, 0.0, contact=True)) == RIGHT
    assert ViewSeeker()(step(right, 0.2, ACTIONS[3], contact=True)) == RIGHT  # a half turn is no hard turn
