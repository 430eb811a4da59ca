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


SQRT_HALF = np.sqrt(0.5)


def test_slide_keeps_the_along_wall_part_of_an_oblique_step(scene):
    """The test world's east wall faces x = 5, so the robot's centre stops at 4.82. From 3 cm short of it, a
    0.08 m step at 45 degrees touches after 0.03 m in x and slides on: it ends at the wall with all of the
    step's 0.0566 m in y; head-on it only closes the 3 cm."""
    start = np.array([4.79, 0.0])
    end = scene.slide(start, start + 0.08 * np.array([SQRT_HALF, SQRT_HALF]))
    assert 4.815 <= end[0] <= 4.82 and end[1] == pytest.approx(0.08 * SQRT_HALF, abs=1e-9)
    assert not scene.collides(*end)
    head_on = scene.slide(start, start + np.array([0.08, 0.0]))
    assert 4.815 <= head_on[0] <= 4.82 and head_on[1] == pytest.approx(0.0, abs=1e-9)


def test_slide_stops_in_a_corner(scene):
    """Into the north-east corner at 45 degrees: the slide along one wall meets the other."""
    start = np.array([4.79, 4.79])
    end = scene.slide(start, start + 0.08 * np.array([SQRT_HALF, SQRT_HALF]))
    assert 4.815 <= end[0] <= 4.82 and 4.815 <= end[1] <= 4.82 and not scene.collides(*end)
