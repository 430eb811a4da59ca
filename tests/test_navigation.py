"""The navigation contract (`cleannav.navigation`): action sources, guards, the reflex table, the path follower."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cleannav.evaluation.policies import make_policy
from cleannav.evaluation.protocol import Variants
from cleannav.navigation import registry, seeker
from cleannav.navigation.contract import ReflexSet
from cleannav.navigation.motion import carrot, follow
from envs import load_world
from envs.robot import FAST, LEFT, RIGHT, SLOW, STRAIGHT
from tests.walked_dijkstra import walked_dijkstra, walked_path

ROOT = Path(__file__).resolve().parents[1]


class Says:
    """A source that acts with `action` (None: passes) and counts the steps it saw."""

    def __init__(self, action):
        self.action, self.seen = action, 0

    def __call__(self, td):
        self.seen += 1
        return self.action


class Replaces:
    def veto(self, td, action):
        return RIGHT if action == STRAIGHT else action


def test_the_first_source_that_acts_wins_every_source_sees_the_step_and_guards_have_the_last_say():
    passes, turns, walks = Says(None), Says(LEFT), Says(FAST)
    reflexes = ReflexSet([passes, turns, walks], [Replaces()])
    assert reflexes.act({}) == LEFT and (passes.seen, turns.seen, walks.seen) == (1, 1, 1)
    assert ReflexSet([passes]).act({}) is None
    assert reflexes.guard({}, STRAIGHT) == RIGHT and reflexes.guard({}, LEFT) == LEFT
    assert ReflexSet().guard({}, STRAIGHT) == STRAIGHT


def test_a_reflex_registered_in_the_table_runs_by_name_and_its_views_are_checked(monkeypatch, tiny_path):
    """One table entry is all a new reflex needs: the protocol's variants accept its name, a trained robot builds it
    for each run, its guard has the last say over the network, and the views it reads are checked."""
    entry = registry.Reflex(
        "turns left, and never drives straight", lambda rng, camera: ReflexSet([Says(LEFT)], [Replaces()]), ("depth",)
    )
    monkeypatch.setitem(registry.REFLEXES, "spin", entry)
    Variants(reflexes=("none", "spin"))
    policy = make_policy(str(ROOT / "pretrained" / "table1_2.pt"))
    env = policy.make_env(load_world(tiny_path), 5)
    policy.reflex = "spin"
    policy.reset(0, env)
    assert int(policy(env.reset())["action"]) == LEFT
    policy.reflexes.sources.clear()  # the network drives; the guard still has its say
    policy.actor = lambda td: td.set("action", __import__("torch").tensor(STRAIGHT))
    assert int(policy(env.reset())["action"]) == RIGHT
    policy.cfg.model.views = ["dirt"]
    with pytest.raises(ValueError, match=r"reflexes: spin reads the depth view, which .*table1_2\.pt's Q-network"):
        policy.reset(0, env)
    env.close()


def test_the_training_reflexes_are_those_the_table_marks():
    assert registry.TRAINING_REFLEXES == ("none", "turn")
    assert set(registry.REFLEXES) == {"none", "turn", "walk", "shield", "explore", "plan"}


def test_the_carrot_is_the_first_waypoint_past_the_lookahead_after_the_nearest():
    path = np.array([[0.0, 0.0], [0.2, 0.0], [0.4, 0.0], [0.6, 0.0], [0.8, 0.0], [1.0, 0.0]])
    index, point = carrot(path, np.array([0.21, 0.1]), 0.5)
    assert index == 1 and point.tolist() == [0.8, 0.0]  # 0.6 is 0.40 m away, 0.8 is 0.60 m
    index, point = carrot(path, np.array([0.21, 0.1]), 0.5, start=3)  # the oracle never steps back on its path
    assert index == 3 and point.tolist() == [0.8, 0.0]
    assert carrot(path, np.array([0.9, 0.0]), 0.5)[1].tolist() == [1.0, 0.0]  # none that far: the path's end
    index, action, heading = follow(path, np.array([0.21, 0.1, 0.0]), 0.4, 0.0, 0.5)
    # 0.17 rad right of the carrot at full speed: the turn rate nearest 2 x that, -pi/12 (action 5)
    assert index == 1 and heading == pytest.approx(np.arctan2(-0.1, 0.59)) and action == 5


def test_the_grid_planner_gives_octile_distances_in_an_open_room_and_paths_that_follow_its_tree():
    """In a room with nothing in it, every shortest grid path is octile: |dr - dc| straight steps and min(dr, dc)
    diagonal ones of 0.1 m cells."""
    from cleannav.navigation.planner import Planner
    from envs import parse_world

    world = parse_world({"size": 4.0, "start": {"x": 0.0, "y": 0.0, "yaw": 0.0}, "obstacles": [], "dirt": [[1.0, 1.0]]})
    planner = Planner(world)
    space = planner.space
    source = space.cell(0.05, 0.05)
    dist, parent = walked_dijkstra(planner, 0.05, 0.05)
    for target in [(0.05, 1.05), (1.05, 0.55), (-0.95, -1.25)]:
        r, c = space.cell(*target)
        dr, dc = abs(r - source[0]), abs(c - source[1])
        assert dist[r, c] == pytest.approx(0.1 * (abs(dr - dc) + math.sqrt(2) * min(dr, dc)))
    path = planner.path((0.05, 0.05), (1.05, 0.55))
    assert np.allclose(path[0], space.centers.reshape(space.n, space.n, 2)[source]) and path[-1].tolist() == [
        1.05,
        0.55,
    ]
    assert np.hypot(*np.diff(path[:-1], axis=0).T).sum() == pytest.approx(dist[space.cell(1.05, 0.55)])
    assert parent[source] is None


def test_the_planners_paths_are_the_walked_dijkstras_cell_for_cell():
    """`Planner.path` reads its path back from SciPy's distances; it is the heap Dijkstra's, ties included, from
    random points to the spots and to other random points, in the test world, two unseen rooms and an apartment."""
    from cleannav.evaluation.suite import ApartmentSuite, UnseenSuite
    from cleannav.navigation.planner import Planner
    from envs import load_world

    rng = np.random.default_rng(0)
    for world in [
        load_world("test"),
        *UnseenSuite(rooms=2, with_test=False).worlds(),
        ApartmentSuite(rooms=1).worlds()[0],
    ]:
        planner = Planner(world)
        centers = planner.space.centers.reshape(planner.space.n, planner.space.n, 2)
        free = np.argwhere(planner.space.free)
        points = [tuple(centers[tuple(free[k])] + rng.uniform(-0.05, 0.05, 2)) for k in rng.choice(len(free), 12)]
        goals = [tuple(xy) for xy in world.dirt_centers[:6]] + points[6:]
        for start, goal in zip(points, goals):
            cells = walked_path(planner, start, goal)
            assert np.array_equal(planner.path(start, goal), np.array([centers[c] for c in cells] + [list(goal)]))


def test_a_column_maps_to_its_bearing_through_the_60_degree_pinhole():
    assert seeker.column_bearing(80.0, 160) == 0.0  # the image's centre: straight ahead
    assert seeker.column_bearing(160.0, 160) == pytest.approx(-math.radians(30))  # the right edge: 30 degrees right
    # column 120 of 160: half way to the right edge, x = 0.5 tan 30 = 0.288675, atan -> 0.281035 rad to the right
    assert seeker.column_bearing(120.0, 160) == pytest.approx(-0.281035, abs=1e-6)
    assert seeker.column_bearing(20.0, 160) == pytest.approx(math.atan(0.75 * math.tan(math.radians(30))))


def _dirt_step(columns: list[int], velocity=(0.4, 0.0), rows: int = 77, width: int = 160):
    import torch
    from tensordict import TensorDict

    dirt = torch.zeros(1, rows, width, dtype=torch.uint8)
    for k, column in enumerate(columns):
        dirt[0, 40 + k % 30, column] = 255
    return TensorDict({"dirt": dirt, "velocity": torch.tensor(velocity)}, [])


def test_the_dirt_seeker_steers_at_the_mean_column_of_ten_dirt_pixels_and_else_drives_straight():
    rule = seeker.DirtSeeker()
    # ten pixels at columns 150..159 (mean 154.5, centre 155): 0.49 rad to the right -> slow down first, then turn
    right = list(range(150, 160))
    assert rule(_dirt_step(right)) == SLOW
    assert rule(_dirt_step(right, (0.2, 0.0))) == RIGHT  # 2 x error beyond pi/6: the hardest right turn
    assert rule(_dirt_step([78, 79, 80, 81] * 3)) == STRAIGHT  # dead ahead at full speed: keep the wheels as they are
    assert rule(_dirt_step(list(range(0, 10)), (0.2, 0.0))) == LEFT  # dirt at the left edge: turn left
    nine = rule(_dirt_step(right[:9]))  # nine pixels are not enough: bump_turn's straight walk
    assert nine == FAST and rule(_dirt_step(right[:9], (0.4, math.pi / 6))) == STRAIGHT
