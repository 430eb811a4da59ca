"""The `map` view (`cleannav.navigation.map_view`): a hand-made own map's cells to pixels, its rotation with the
heading and its channels, against hand computation; the transform on envs; a robot that trains with it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from cleannav.d3qn.training import train_d3qn
from cleannav.evaluation.protocol import Protocol, evaluate
from cleannav.navigation.map_view import EXPLORED_KEY, LAYERS, CoverageReward, OwnMapView, egocentric
from cleannav.navigation.own_map import OwnMap
from cleannav.perception import perception_transforms
from envs import Camera, CleaningEnv, load_world
from modules.d3qn import MAP_CELLS, MAP_LAYERS, VIEWS
from tests.test_d3qn import SMALL_IMAGES, config

CAMERA = (128, 160)


def hand_map() -> OwnMap:
    """An own map of 32 x 32 m from (-16, -16), cells of 0.1 m on the world's tenths, nothing in it yet."""
    own = OwnMap(CAMERA)
    own.origin = np.array([-16.0, -16.0])
    return own


def set_pixels(view: np.ndarray, layer: str) -> list[tuple[int, int]]:
    return [tuple(rc) for rc in np.argwhere(view[LAYERS.index(layer)] == 255)]


def test_the_layers_are_the_networks_channels():
    assert len(LAYERS) == MAP_LAYERS and VIEWS["map"].shape() == (MAP_LAYERS, MAP_CELLS, MAP_CELLS)


def test_an_obstacle_cell_lands_on_the_pixel_where_the_robot_sees_it_and_turns_with_the_heading():
    """The obstacle cell x 1.0-1.1, y 0.0-0.1. Facing +x from (0, 0): 1.0-1.1 m ahead and 0-0.1 m to the left, the
    pixel whose span is 1.0-1.2 m ahead (row 32 - 1 - 5 = 26) and 0-0.2 m left (column 31). Facing +y: the cell is
    0-0.1 m ahead (row 31) and 1.0-1.1 m to the right (column 32 + 5 = 37)."""
    own = hand_map()
    own.obstacle[own.cell(1.05, 0.05)] = 5
    assert set_pixels(egocentric(own, np.array([0.0, 0.0, 0.0])), "obstacle") == [(26, 31)]
    assert set_pixels(egocentric(own, np.array([0.0, 0.0, math.pi / 2])), "obstacle") == [(31, 37)]
    assert set_pixels(egocentric(own, np.array([0.0, 0.0, math.pi])), "obstacle") == [(37, 32)]  # behind, right


def test_a_pixel_spans_two_by_two_cells_and_outside_the_view_nothing_shows():
    own = hand_map()
    for x in (1.05, 1.15):  # both cells under pixel (26, 31) facing +x
        own.obstacle[own.cell(x, 0.15)] = 5
    own.obstacle[own.cell(7.05, 0.05)] = 5  # 7 m ahead: beyond the view's 6.4 m
    assert set_pixels(egocentric(own, np.array([0.0, 0.0, 0.0])), "obstacle") == [(26, 31)]


def test_each_layer_is_its_channel():
    """Seen floor at 4 cells, all explored: a remembered spot (2 dirt points) on one, a spot seen once only (1 point:
    not remembered) on another, the robot's trail on a third; then a block of seen floor, none of it explored: all
    of it frontier."""
    own = hand_map()
    cells = {name: own.cell(*xy) for name, xy in (("behind", (-0.95, 0.05)), ("spot", (0.45, 0.45)),
                                                    ("here", (0.05, 0.05)), ("once", (-1.45, -1.45)))}  # fmt: skip
    for cell in cells.values():
        own.floor[cell] = 1
    own.explored[:] = True
    own.dirt[cells["spot"]], own.dirt[cells["once"]], own.trail[cells["here"]] = 2, 1, True
    view = egocentric(own, np.array([0.0, 0.0, 0.0]))
    assert set_pixels(view, "floor") == [(29, 29), (31, 31), (36, 31), (39, 39)]  # rows: 31.5 - metres ahead / 0.2
    assert set_pixels(view, "trail") == [(31, 31)]
    spots = set_pixels(view, "dirt")
    assert (29, 29) in spots and all(abs(r - 29) <= 2 and abs(c - 29) <= 2 for r, c in spots)
    assert set_pixels(view, "obstacle") == [] and set_pixels(view, "frontier") == []
    own.floor[:], own.explored[:] = 0, False
    own.floor[150:171, 150:171] = 1  # x and y -1.0 to 1.1 m
    frontier = set_pixels(egocentric(own, np.array([0.0, 0.0, 0.0])), "frontier")
    assert len(frontier) > 50 and all(26 <= r <= 36 and 26 <= c <= 36 for r, c in frontier)


def test_an_empty_map_is_an_empty_view():
    view = egocentric(OwnMap(CAMERA), np.array([0.0, 0.0, 0.0]))
    assert view.shape == (MAP_LAYERS, MAP_CELLS, MAP_CELLS) and view.dtype == np.uint8 and not view.any()


def _mapped_env(tiny_path, count: int = 1):
    def one():
        return CleaningEnv(tiny_path, Camera(32, 24, depth_gt=True, dirt_gt=True), seed=0)

    base = one() if count == 1 else SerialEnv(count, one)
    chain = perception_transforms("ground_truth", image_size=(24, 32))
    chain.append(OwnMapView((24, 32)))
    return TransformedEnv(base, chain)


def test_the_transform_maps_what_the_robot_sees_and_starts_over_at_each_reset(tiny_path):
    env = _mapped_env(tiny_path)
    check_env_specs(env, seed=0)
    rollout = env.rollout(6, break_when_any_done=False)
    views = rollout["next", "map_stack"]
    assert views.shape == (6, MAP_LAYERS, MAP_CELLS, MAP_CELLS) and views.dtype == torch.uint8
    assert views[-1, LAYERS.index("floor")].any() and views[-1, LAYERS.index("trail"), 31:33, 31:33].all()
    fresh = env.reset()["map_stack"][LAYERS.index("trail")]
    assert fresh.sum() < views[-1, LAYERS.index("trail")].sum()  # the start's footprint only


def test_the_transform_keeps_one_map_an_env_of_a_batch(tiny_path):
    env = _mapped_env(tiny_path, 2)
    check_env_specs(env, seed=0)
    assert env.rollout(3)["next", "map_stack"].shape == (2, 3, MAP_LAYERS, MAP_CELLS, MAP_CELLS)
    memories = env.transform[-1].memories
    assert len(memories) == 2
    first, kept = memories
    env.reset(TensorDict({"_reset": torch.tensor([[True], [False]])}, [2]))  # the first env alone starts over
    assert env.transform[-1].memories[1] is kept and env.transform[-1].memories[0] is not first


def test_the_transform_writes_the_floor_its_map_counts_explored_in_square_metres(tiny_path):
    env = _mapped_env(tiny_path)
    rollout = env.rollout(4)
    explored = rollout["next", EXPLORED_KEY]
    assert explored.shape == (4, 1) and explored.dtype == torch.float32
    own = env.transform[-1].memories[0].map
    assert float(explored[-1]) == pytest.approx(own.explored.sum() * 0.1 * 0.1)  # cells of 0.1 m
    assert (explored.diff(dim=0) >= 0).all() and float(explored[-1]) > 0


def test_the_coverage_reward_pays_k_e_a_square_metre_newly_explored():
    now = TensorDict({EXPLORED_KEY: torch.tensor([[2.0], [5.0]])}, [2])
    after = TensorDict({EXPLORED_KEY: torch.tensor([[2.5], [5.0]]), "reward": torch.tensor([[-0.01], [0.07]])}, [2])
    paid = CoverageReward(0.2)._step(now, after)["reward"]
    torch.testing.assert_close(paid, torch.tensor([[-0.01 + 0.2 * 0.5], [0.07]]))  # circling over seen floor: 0


def test_the_coverage_reward_asks_for_the_map_view(tiny_path, tmp_path):
    cfg = config("perception=ground_truth", *SMALL_IMAGES, f"world={tiny_path}", "coverage=0.2", f"out={tmp_path}/r")
    with pytest.raises(ValueError, match=r"coverage \(0.2\) reads the robot's own map, but model.views has no 'map'"):
        train_d3qn(cfg)
    assert not (tmp_path / "r").exists()


def test_a_robot_with_the_map_view_trains_and_acts(tiny_path, tmp_path):
    common = (
        "perception=ground_truth",
        *SMALL_IMAGES,
        f"world={tiny_path}",
        "model.views=[depth,dirt,map]",
        "logger.backend=none",
        "replay.storage=memory",
        "episodes=2",
        "random_episodes=1",
        "eval.every=0",
        "max_episode_steps=12",
        "optim.batch_size=4",
    )
    result = train_d3qn(config(*common, f"out={tmp_path / 'run'}"))  # the frame store, the map kept whole
    assert len(result["history"]) == 2 and result["history"][-1]["updates"] > 0
    paid = train_d3qn(config(*common, "coverage=1.0", f"out={tmp_path / 'paid'}"))["history"]
    assert paid[0]["reward"] > result["history"][0]["reward"]  # the same random episode, its new floor paid
    actor = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)["actor"]
    assert any(key.startswith("module.0.module.cnns.2.net") for key in actor)  # the map's CNN
    checkpoint = str(tmp_path / "run" / "checkpoint.pt")
    runs = evaluate(load_world(tiny_path), [checkpoint], tmp_path / "eval", Protocol(2, 10, lockstep=0))
    assert [run["steps"] for run in runs["run"]["runs"]] == [10, 10]  # side by side, a map each
