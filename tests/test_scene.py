"""The pybullet scene: what the camera sees depends on the world and the pose only."""

from __future__ import annotations

import numpy as np
import pytest

from envs import load_world
from envs.scene import Scene


@pytest.fixture(scope="module")
def scene():
    scene = Scene(load_world("test"))
    yield scene
    scene.close()


@pytest.mark.parametrize("ahead", [(1.65, -1.0), (1.75, -1.0)], ids=["near-miss", "collision"])
def test_renders_do_not_depend_on_the_last_collision_query(scene, ahead):
    """The test world's box at (2, -1) stands 1.2 m ahead of the camera: the robot's footprint tested just
    before it (a near miss, or a collision) must not appear in the picture, nor in the depth truth."""
    pose = np.array([0.6, -1.0, 0.0])
    assert scene.collides(*ahead) == (ahead[0] > 1.8 - 0.18)
    rgb_near, depth_near = scene.render(pose)
    assert scene.collides(-4.9, 4.0)  # far behind the camera, against the west wall
    rgb_far, depth_far = scene.render(pose)
    np.testing.assert_array_equal(rgb_near, rgb_far)
    np.testing.assert_array_equal(depth_near, depth_far)
