"""Floor-plan geometry of a world: obstacle footprints, clearances and the reachable free space.

Hand-written because it is 2-D planning geometry on a handful of convex shapes (no well-kept
library covers exactly this without a heavy dependency); pybullet still decides the collisions.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import cv2
import numpy as np

if TYPE_CHECKING:
    from envs.world import Obstacle, World


def triangle(side: float, yaw: float, x: float = 0.0, y: float = 0.0) -> np.ndarray:
    """(3, 2) counter-clockwise corners of an equilateral triangle centred at (x, y)."""
    r = side / math.sqrt(3.0)
    angles = yaw + np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])
    return np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1) + [x, y]


def polygon(obstacle: "Obstacle") -> np.ndarray:
    """(K, 2) counter-clockwise footprint corners of a box or prism."""
    if hasattr(obstacle, "side"):
        return triangle(obstacle.side, obstacle.yaw, obstacle.x, obstacle.y)
    length, width = obstacle.size
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=np.float64) * [length / 2, width / 2]
    c, s = math.cos(obstacle.yaw), math.sin(obstacle.yaw)
    return local @ np.array([[c, s], [-s, c]]) + [obstacle.x, obstacle.y]


def signed_distance(points: np.ndarray, obstacle: "Obstacle") -> np.ndarray:
    """Distance from each point to the obstacle's footprint; negative inside."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if hasattr(obstacle, "radius"):
        return np.hypot(points[:, 0] - obstacle.x, points[:, 1] - obstacle.y) - obstacle.radius
    corners = polygon(obstacle)
    edges = np.roll(corners, -1, axis=0) - corners
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1, keepdims=True)
    plane = ((points[:, None, :] - corners[None]) * normals[None]).sum(-1)
    t = ((points[:, None, :] - corners[None]) * edges[None]).sum(-1) / (edges * edges).sum(-1)
    closest = corners[None] + np.clip(t, 0.0, 1.0)[..., None] * edges[None]
    outside = np.linalg.norm(points[:, None, :] - closest, axis=-1).min(axis=1)
    inside = plane.max(axis=1)
    return np.where(inside > 0, outside, inside)


def _bounds(obstacle: "Obstacle") -> tuple[tuple[float, float], tuple[float, float]]:
    """((x_min, x_max), (y_min, y_max)) of the footprint."""
    if hasattr(obstacle, "radius"):
        return (
            (obstacle.x - obstacle.radius, obstacle.x + obstacle.radius),
            (obstacle.y - obstacle.radius, obstacle.y + obstacle.radius),
        )
    corners = polygon(obstacle)
    return tuple((float(corners[:, i].min()), float(corners[:, i].max())) for i in range(2))


def extent(obstacle: "Obstacle") -> float:
    """The largest |x| or |y| the footprint reaches (for the inside-the-room check)."""
    return max(abs(v) for span in _bounds(obstacle) for v in span)


def clearance(points: np.ndarray, obstacles: Sequence["Obstacle"], size: float) -> np.ndarray:
    """Distance from each point to the nearest wall or obstacle (negative when inside one)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    result = size / 2 - np.abs(points).max(axis=1)
    for obstacle in obstacles:
        result = np.minimum(result, signed_distance(points, obstacle))
    return result


class FreeSpace:
    """The cells of a fine grid where the robot's centre may stand, and those reachable from the start."""

    def __init__(self, world: "World", radius: float, resolution: float = 0.05) -> None:
        self.world = world
        self.resolution = resolution
        self.n = int(math.ceil(world.size / resolution))
        self.axis = (np.arange(self.n) + 0.5) * resolution - world.size / 2
        xs, ys = np.meshgrid(self.axis, self.axis, indexing="xy")
        self.centers = np.stack([xs.ravel(), ys.ravel()], axis=1)
        self.free = self._free(radius)
        self.reachable = self._flood(self.cell(world.start.x, world.start.y))

    def _free(self, radius: float) -> np.ndarray:
        """`clearance >= radius` on the grid, each obstacle measured only within `radius` of its bounding box.

        A cell farther than `radius` from the box along an axis is farther from the footprint too, so the mask is
        the same as measuring every cell against every obstacle, several times faster in a cluttered room.
        """
        inner = np.abs(self.axis) <= self.world.size / 2 - radius
        free = inner[:, None] & inner[None, :]
        for obstacle in self.world.obstacles:
            (x_low, x_high), (y_low, y_high) = _bounds(obstacle)
            rows, cols, xs, ys = self._window(x_low - radius, x_high + radius, y_low - radius, y_high + radius)
            points = np.stack([xs.ravel(), ys.ravel()], axis=1)
            free[rows, cols] &= (signed_distance(points, obstacle) >= radius).reshape(xs.shape)
        return free

    def _window(
        self, x_low: float, x_high: float, y_low: float, y_high: float
    ) -> tuple[slice, slice, np.ndarray, np.ndarray]:
        """The grid's rows and columns whose centres lie in the rectangle, and those centres' x and y."""

        def span(low: float, high: float) -> slice:
            return slice(int(np.searchsorted(self.axis, low, "left")), int(np.searchsorted(self.axis, high, "right")))

        rows, cols = span(y_low, y_high), span(x_low, x_high)
        xs, ys = np.meshgrid(self.axis[cols], self.axis[rows], indexing="xy")
        return rows, cols, xs, ys

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """(row, column) of the grid cell holding a point; rows run along y."""
        col = min(max(int((x + self.world.size / 2) / self.resolution), 0), self.n - 1)
        row = min(max(int((y + self.world.size / 2) / self.resolution), 0), self.n - 1)
        return row, col

    def _flood(self, seed: tuple[int, int]) -> np.ndarray:
        """The free cells 4-connected to `seed` (OpenCV's connected components)."""
        if not self.free[seed]:
            return np.zeros_like(self.free)
        _, labels = cv2.connectedComponents(self.free.astype(np.uint8), connectivity=4)
        return labels == labels[seed]

    def can_reach(self, x: float, y: float) -> bool:
        """Whether the robot's centre can be brought to this point from the start."""
        return bool(self.reachable[self.cell(x, y)])

    def random_pose(self, rng: np.random.Generator) -> np.ndarray:
        """(x, y, yaw): a reachable cell's centre drawn uniformly, and a uniform yaw."""
        x, y = self.centers[rng.choice(np.flatnonzero(self.reachable.ravel()))]
        return np.array([x, y, rng.uniform(-math.pi, math.pi)])

    def can_visit(self, x: float, y: float, radius: float) -> bool:
        """Whether some reachable centre lies within `radius` of the point (a dirt visit)."""
        rows, cols, xs, ys = self._window(x - radius, x + radius, y - radius, y + radius)
        return bool(self.reachable[rows, cols][np.hypot(xs - x, ys - y) < radius].any())
