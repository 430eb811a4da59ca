"""The top-down episode picture: every element is drawn in its colour, and the file is a PNG."""

import numpy as np
import torch

from cleannav.files import read_png
from cleannav.report.route_map import BUMP, DIRT, OBSTACLE, ROUTE, START, route_from_rollout, route_grid, save_route_map
from envs import Camera, CleaningEnv, Rules, load_world


def has_colour(image: np.ndarray, rgb) -> bool:
    return bool((np.abs(image.astype(int) - np.array(rgb)).sum(-1) < 30).any())


def test_route_map_from_an_eval_rollout(tiny_path, tmp_path):
    env = CleaningEnv(tiny_path, Camera(rgb=False), Rules(mode="eval"))
    rollout = env.rollout(30, policy=lambda td: td.set("action", torch.tensor(4)))
    poses, bumps = route_from_rollout(rollout)
    assert poses.shape == (31, 3)
    assert len(bumps) == 1  # 22 free steps to the east wall, then one bump held for 8 steps
    world = load_world(tiny_path)
    path = save_route_map(tmp_path / "maps" / "route.png", world, poses, bumps, title="tiny run 1:\nstuck, 30 steps")
    image = read_png(path)
    side = read_png(save_route_map(tmp_path / "plain.png", world, poses, bumps)).shape[0]
    band = image.shape[0] - side
    assert image.shape[1] == side and band == 2 * max(24, side // 16)  # the square map under two title lines
    assert (image[:band] < 128).any() and (image[band // 2 - 2 : band // 2 + 2] == 255).all()  # two lines, a gap
    for colour in (ROUTE, BUMP, START, DIRT, OBSTACLE):
        assert has_colour(image, colour), colour
    assert not list(path.parent.glob(".*.tmp"))


def test_route_grid_shows_each_map_under_its_labels_without_the_maps_own_title(tiny_path, tmp_path):
    world = load_world(tiny_path)
    poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    titled = save_route_map(tmp_path / "a.png", world, poses, np.zeros((0, 2)), title="tiny run 1: stuck, 2 steps")
    plain = save_route_map(tmp_path / "b.png", world, poses, np.zeros((0, 2)))
    tile = read_png(plain).shape[0]
    grid = route_grid([str(titled), str(plain)], [("tiny", "run 1"), ("tiny", "run 1")], tile=tile)
    assert grid.shape == (tile + 40, 2 * tile, 3)
    np.testing.assert_array_equal(grid[40:, :tile], grid[40:, tile:])  # the title gone, the map the same
    assert (grid[:40] < 128).any()  # the labels drawn above
