"""The top-down episode picture: every element is drawn in its colour, and the file is a PNG."""

import numpy as np
import torch

from cleannav.files import read_png
from cleannav.report.route_map import BUMP, DIRT, OBSTACLE, ROUTE, START, route_from_rollout, save_route_map
from envs import CleaningEnv, load_world


def has_colour(image: np.ndarray, rgb) -> bool:
    return bool((np.abs(image.astype(int) - np.array(rgb)).sum(-1) < 30).any())


def test_route_map_from_an_eval_rollout(tiny_path, tmp_path):
    env = CleaningEnv(tiny_path, mode="eval", rgb=False)
    rollout = env.rollout(30, policy=lambda td: td.set("action", torch.tensor(4)))
    poses, bumps = route_from_rollout(rollout)
    assert poses.shape == (31, 3)
    assert len(bumps) == 1  # 22 free steps to the east wall, then one bump held for 8 steps
    path = save_route_map(tmp_path / "maps" / "route.png", load_world(tiny_path), poses, bumps, title="tiny")
    image = read_png(path)
    assert image is not None and image.shape[0] == image.shape[1]
    for colour in (ROUTE, BUMP, START, DIRT, OBSTACLE):
        assert has_colour(image, colour), colour
    assert not list(path.parent.glob(".*.tmp"))
