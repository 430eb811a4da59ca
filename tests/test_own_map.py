"""The robot's own map (`cleannav.navigation.own_map`) and the frontier explorer that drives on it, against hand
computation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from cleannav.navigation.explorer import FrontierExplorer
from cleannav.navigation.own_map import OwnMap, camera_rays
from cleannav.perception import DEPTH_M_PER_BYTE
from envs.robot import ACTIONS, N_ACTIONS
from envs.scene import CAMERA_HEIGHT
from tests.test_reflexes import facing_wall

CAMERA = (128, 160)


def test_camera_rays_span_the_60_degree_view_and_the_cameras_aspect():
    x, y = camera_rays(128, 160, CAMERA)
    tan = math.tan(math.radians(30))
    assert float(x[0, -1]) == pytest.approx(tan * 159 / 160) and float(x[0, 0]) == pytest.approx(-tan * 159 / 160)
    assert float(y[-1, 0]) == pytest.approx(tan * 128 / 160 * 127 / 128)


def test_a_wall_ahead_becomes_obstacle_cells_and_the_floor_before_it_explored_within_see_range(tiny_path):
    """From (0.2, -0.3) facing +x the tiny world's wall is 1.8 m ahead (x = 2, depth to a 5.9 cm byte step); a
    level camera 0.30 m up over a 49.6-degree vertical view sees the floor from 0.65 m ahead (x = 0.85) on."""
    own = OwnMap(CAMERA, see_range=1.2)
    own.update(np.array([0.2, -0.3, 0.0]), facing_wall(tiny_path, 0.2, -0.3))
    centers = lambda mask: np.array([own.center(r, c) for r, c in np.argwhere(mask)])  # noqa: E731
    wall, floor = centers(own.blocked()), centers(own.floor > 0)
    assert len(wall) > 10 and wall[:, 0].min() > 1.85 and wall[:, 0].max() < 2.15
    seen = floor[np.hypot(floor[:, 0] - 0.2, floor[:, 1] + 0.3) > 0.3]  # the robot's own footprint aside
    assert seen[:, 0].min() > 0.75 and seen[:, 0].max() < 2.1  # cells of 0.1 m: centres up to 2.05
    explored = centers(own.explored)
    far = explored[np.hypot(explored[:, 0] - 0.2, explored[:, 1] + 0.3) > 0.55]  # beyond where it passed
    assert len(far) > 10 and far[:, 0].max() < 0.2 + 1.2 + 0.1


def floor_view(dirty_row: int) -> tuple[torch.Tensor, torch.Tensor, float]:
    """A synthetic view of bare floor (bytes of each row's z = CAMERA_HEIGHT / ray_y), with the middle 20 columns
    of `dirty_row` dirty in the dirt view (its bottom 77 rows); and that row's z as the bytes give it."""
    _, ray_y = camera_rays(*CAMERA, CAMERA)
    z = torch.where(ray_y > 0, CAMERA_HEIGHT / ray_y.clamp(min=1e-6), torch.zeros_like(ray_y)).clamp(max=14.9)
    depth = (z / DEPTH_M_PER_BYTE).round().to(torch.uint8)[None]
    dirt = torch.zeros(1, 77, 160, dtype=torch.uint8)
    dirt[0, dirty_row - (128 - 77), 70:90] = 255
    return depth, dirt, float(depth[0, dirty_row, 80]) * DEPTH_M_PER_BYTE


def test_dirt_it_sees_is_remembered_where_it_lies_and_forgotten_with_its_tile_once_cleaned():
    depth, dirt, z = floor_view(100)
    own = OwnMap(CAMERA)
    own.update(np.array([0.0, 0.0, math.pi / 2]), depth, dirt)  # facing +y: the spot lies z m ahead
    spot = own.center(*np.unravel_index(own.dirt.argmax(), own.dirt.shape))
    assert int(own.dirt.max()) >= 2 and spot == pytest.approx([0.0, z], abs=0.1)
    assert own.spots()[own.cell(0.0, z - 0.3)]  # within reach of it: a visit from there cleans it
    own.update(np.array([0.0, z - 0.6, math.pi / 2]), depth, torch.zeros_like(dirt), cleaned=True)
    assert int(own.dirt.max()) == 0


def open_map() -> OwnMap:
    """4 x 4 m of seen floor (40 x 40 cells from (-2, -2)), all explored but a 5 x 5-cell block at x 1.0-1.5,
    y -0.2-0.3 (rows 18-22, columns 30-34)."""
    own = OwnMap(CAMERA, size=4.0)
    own.origin = np.array([-2.0, -2.0])
    own.floor[:] = 1
    own.explored[:] = True
    own.explored[18:23, 30:35] = False
    return own


def test_the_plan_goes_straight_to_the_nearest_cell_that_sees_unexplored_floor():
    """From cell (20, 5) the nearest cell with 5 unexplored cells in its 5 x 5 square is (20, 28): 23 steps."""
    path, goal = open_map().plan(np.array([-1.45, 0.05, 0.0]))
    assert goal == "frontier" and len(path) == 24
    assert path[0] == pytest.approx([-1.45, 0.05]) and path[-1] == pytest.approx([0.85, 0.05])
    assert np.allclose(path[:, 1], 0.05)


def test_a_remembered_spot_comes_before_a_nearer_frontier():
    """A spot at cell (5, 35) is within reach (0.4 m, 4 cells) from (5, 31), 26 steps away; the frontier is 23."""
    own = open_map()
    own.dirt[5, 35] = 3
    path, goal = own.plan(np.array([-1.45, 0.05, 0.0]))
    assert goal == "spot" and path[-1] == pytest.approx([1.15, -1.45])


def test_paths_keep_the_robots_radius_and_margin_from_obstacles_and_a_done_map_has_no_goal():
    own = open_map()
    own.obstacle[8:33, 15] = 5  # a wall at x = -0.45 from y = -1.2 to 1.3
    path, goal = own.plan(np.array([-1.45, 0.05, 0.0]))
    wall = np.array([own.center(r, 15) for r in range(8, 33)])
    assert goal == "frontier" and own.frontier()[own.cell(*path[-1])]
    assert np.hypot(*(path[:, None] - wall[None]).transpose(2, 0, 1)).min() > 0.18 + 0.12
    own.explored[:] = True
    assert own.plan(np.array([-1.45, 0.05, 0.0]))[1] == ""


def test_a_robot_pressed_against_a_wall_plans_its_way_out_and_then_keeps_the_margin():
    """At x = -0.68 the robot's centre is 0.23 m from the wall's cell centres (x = -0.45), inside the 0.30 m
    clearance, and its contacts marked its own cell and the one ahead (columns 13-14): it starts out over the cells
    under it and those its body fits in (1.8 cells from every obstacle cell) within 0.5 m, beyond which the path
    keeps the clearance. Without that way out its search could not leave its own cell: no goal at all."""
    own = open_map()
    own.obstacle[8:33, 15] = 5
    own.obstacle[19:22, 13:15] = 10
    start = np.array([-0.68, 0.05, 0.0])
    path, goal = own.plan(start)
    wall = np.array([own.center(r, c) for r in range(8, 33) for c in (13, 14, 15) if own.blocked()[r, c]])
    gap = np.hypot(*(path[:, None] - wall[None]).transpose(2, 0, 1)).min(axis=1)
    far = np.hypot(*(path - start[:2]).T) > 0.5 + 0.1
    assert goal == "frontier" and far.any() and gap[far].min() > 0.18 + 0.12


def step(depth: torch.Tensor, dirt: torch.Tensor, pose=(0.2, -0.3, 0.0), left: int = 2) -> TensorDict:
    return TensorDict(
        {
            "depth": depth,
            "dirt": dirt,
            "pose": torch.tensor(pose, dtype=torch.float32),
            "velocity": torch.tensor([0.4, 0.0]),
            "contact_steps": torch.tensor([0]),
            "dirt_left": torch.tensor([left]),
        }
    )


def test_the_explorer_takes_the_wheels_after_its_patience_without_dirt_and_gives_them_back_when_dirt_shows(tiny_path):
    depth, clean = facing_wall(tiny_path, 0.2, -0.3), torch.zeros(1, 77, 160, dtype=torch.uint8)
    dirty = clean.clone()
    dirty[0, 60:62, 70:80] = 255  # 20 dirt pixels
    explorer = FrontierExplorer(CAMERA, patience=2)
    assert explorer(step(depth, clean)) is None  # 1 step without dirt
    action = explorer(step(depth, clean))  # 2: it drives to the nearest floor it has not looked at
    assert action in range(N_ACTIONS) and explorer.goal == "frontier" and len(explorer.path) > 1
    assert explorer(step(depth, dirty)) is None and len(explorer.path) == 0  # dirt shows: the network's turn
    explorer.quiet = 5  # the dirt out of view again: it drives to where it saw it
    assert explorer(step(depth, clean)) in range(N_ACTIONS) and explorer.goal == "spot"
    explorer.map.dirt[:], explorer.map.explored[:], explorer.path = 0, True, np.zeros((0, 2))
    assert explorer(step(depth, clean)) is None  # nothing left to go to: the wheels go back, and it looks again
    assert not explorer.map.explored.any()


def wall_ahead() -> OwnMap:
    """Seen floor with a wall of obstacle cells across column 25 (centres at x = 0.55), y -0.95 to 1.05."""
    own = open_map()
    own.obstacle[10:31, 25] = 5
    return own


def test_the_map_guard_keeps_an_action_that_stays_clear_and_swaps_one_that_runs_into_the_wall():
    """At 0.4 m/s (0.08 m a step) from (0, 0.05) towards the wall at x = 0.55, no action pair stays out of reach
    (0.25 m) of it for 8 steps: the guard takes the pair that stays clear longest instead of going straight on."""
    from cleannav.navigation.guard import MapGuard
    from envs.robot import FAST, STRAIGHT

    guard = MapGuard(wall_ahead())
    pose, wall = np.array([0.0, 0.05, 0.0]), guard.map.obstacles_near(0.0, 0.05, 1.0)
    assert len(wall) == 17 and wall[:, 0] == pytest.approx(np.full(17, 0.55))  # |y - 0.05| <= 0.835: 17 rows
    td = TensorDict({"pose": torch.tensor(pose, dtype=torch.float32), "velocity": torch.tensor([0.4, 0.0])})
    assert guard._clear_steps(pose, 0.4, 0.0, FAST, wall) < guard.horizon  # no second action saves it in 8 steps
    swapped = guard.veto(td, STRAIGHT)
    assert swapped != STRAIGHT and guard._clear_steps(pose, 0.4, 0.0, swapped, wall) > guard._clear_steps(
        pose, 0.4, 0.0, STRAIGHT, wall
    )
    far = TensorDict({"pose": torch.tensor([-1.0, 0.05, 0.0]), "velocity": torch.tensor([0.4, 0.0])})
    assert guard.veto(far, STRAIGHT) == STRAIGHT  # 1.55 m off: 8 steps (0.64 m) stay clear
    near = np.array([0.25, 0.05, 0.0])  # 0.3 m off: the first step already ends within reach of it
    assert guard._clear_steps(near, 0.4, 0.0, STRAIGHT, wall) == 0
    pressed = TensorDict({"pose": torch.tensor(near, dtype=torch.float32), "velocity": torch.tensor([0.4, 0.0])})
    assert guard.veto(pressed, STRAIGHT) == STRAIGHT  # getting out is the escape turn's part


def test_a_contact_marks_the_side_the_obstacle_held_the_robot_back_on():
    """Commanded 45 degrees up-right at 0.4 m/s from (0, 0): the step would end at (0.057, 0.057); a wall above
    lets it slide to (0.057, 0) only, so it touched straight up, at its 0.18 m radius (+3 cm): (0.057, 0.21)."""
    explorer = FrontierExplorer(CAMERA)
    explorer.memory.pose = np.array([0.0, 0.0, math.pi / 4])
    slid = np.array([0.4 * 0.2 * math.cos(math.pi / 4), 0.0, math.pi / 4])
    td = TensorDict({"velocity": torch.tensor([0.4, 0.0])})
    assert explorer.touched(slid, td) == pytest.approx([0.0566, 0.21], abs=1e-3)
    assert explorer.touched(explorer.pose, TensorDict({"velocity": torch.tensor([0.0, 0.0])})) == pytest.approx(
        [0.21 * math.cos(math.pi / 4), 0.21 * math.sin(math.pi / 4)]
    )  # no motion to tell by: straight ahead


def test_the_escape_turn_faces_a_corner_robot_to_the_room_the_shorter_way():
    """Pressed into the corner of walls at x = -2 and y = -2 (their cells' centres at -1.95) from (-1.8, -1.8),
    facing down: the 11 wall cells within 0.4 m lie symmetric about the diagonal, so the way out is +45 degrees, 135
    degrees to the left: a left turn of ceil(135 / 6) = 23 steps, the turn rate first, then the slow speed."""
    from cleannav.navigation.reflexes import EscapeTurn
    from envs.robot import LEFT, SLOW

    explorer = FrontierExplorer(CAMERA, patience=100)
    explorer.memory.map = open_map()
    explorer.map.obstacle[0, :] = explorer.map.obstacle[:, 0] = 5
    escape = EscapeTurn(explorer)
    pose = np.array([-1.8, -1.8, -math.pi / 2])

    def td(contacts, w=0.0):
        return TensorDict(
            {
                "pose": torch.tensor(pose, dtype=torch.float32),
                "velocity": torch.tensor([0.4, w]),
                "contact_steps": torch.tensor([contacts]),
            }
        )

    assert escape(td(0)) is None
    assert escape._way_out(pose, td(1)) == pytest.approx(math.pi / 4, abs=1e-6)
    assert escape(td(1)) == LEFT and escape.steps == 22
    assert escape(td(2, w=ACTIONS[LEFT])) == SLOW
