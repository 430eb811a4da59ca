"""The robot's own floor map, from what its perception shows and its odometry: the floor it has seen, the obstacles,
the dirt it saw and has not visited; and shortest paths on it to the nearest remembered spot or unexplored frontier.

Hand-written: an occupancy grid of a few thousand cells and a breadth-first search on it; no well-kept library in
the stack maps a depth image onto a floor grid (no ROS costmap or scipy dependency for one reflex).
The odometry is the env's `pose`, exact: a real base's wheel odometry drifts (a choice, stated where it is used).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDictBase

from cleannav.perception import DEPTH_M_PER_BYTE
from envs import VISIT_RADIUS
from envs.robot import integrate
from envs.scene import CAMERA_HEIGHT, CAMERA_HFOV
from envs.world import ROBOT_RADIUS


def camera_rays(h: int, w: int, camera: tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
    """Each pixel's ray (x right, y down) per metre of z-depth for an (h, w) image over the (H, W) `camera`'s view."""
    tan_x = math.tan(math.radians(CAMERA_HFOV / 2))
    tan_y = tan_x * camera[0] / camera[1]  # the vertical view follows the camera's aspect
    x = (torch.arange(w) + 0.5 - w / 2) / (w / 2) * tan_x
    y = (torch.arange(h) + 0.5 - h / 2) / (h / 2) * tan_y
    return x.expand(h, w), y[:, None].expand(h, w)


def _disk(radius_cells: float) -> list[tuple[int, int]]:
    r = int(math.ceil(radius_cells))
    return [(dr, dc) for dr in range(-r, r + 1) for dc in range(-r, r + 1) if math.hypot(dr, dc) <= radius_cells]


def _dilate(mask: np.ndarray, offsets: list[tuple[int, int]]) -> np.ndarray:
    """`mask` grown by every (row, col) offset (cells beyond the edge count as empty)."""
    r = max(max(abs(a), abs(b)) for a, b in offsets)
    padded = np.pad(mask, r)
    out = np.zeros_like(mask)
    n, m = mask.shape
    for dr, dc in offsets:
        out |= padded[r + dr : r + dr + n, r + dc : r + dc + m]
    return out


_RING = _disk(1.5)  # the 8 neighbours and the cell
BODY_WEIGHT = 10
"""Floor points a step adds under the robot: it drove there, whatever a noisy depth frame said."""
BLIND = 0.7
"""A level camera 0.30 m up with a 49.6-degree vertical view first sees the floor 0.65 m ahead: a plan counts the
floor within 0.7 m of the robot as seen (where it is not an obstacle), so one can start from there."""
ESCAPE = 0.5
"""How far a plan may start inside an obstacle's clearance: a slow hard turn's 0.38 m radius and a cell more."""


class OwnMap:
    """A `resolution` m floor grid `size` m across, centred on the first pose. Each depth frame's pixels become
    points: on the floor (within `rise` of the floor a level camera `CAMERA_HEIGHT` m up sees there) or an obstacle
    (higher, or above the horizon), out to `map_range` m; floor seen within `see_range` m is explored (a spot there
    would show in the dirt view), and so is the floor the robot passed within `VISIT_RADIUS` (it cleaned it). Dirt
    pixels on the floor mark remembered spots until the robot passes within `VISIT_RADIUS`. `trail`: the cells its
    body has covered. A cell is an obstacle
    with 2 obstacle points out to `obstacle_range` m and more of them than floor points (FCRNO2's depth is noisy,
    more so far off); a contact step marks the cell it touched, and the floor under the robot counts `BODY_WEIGHT`
    points a step. Paths keep the robot's radius plus `margin` from obstacles, over floor it has seen."""

    def __init__(
        self,
        camera: tuple[int, int],
        resolution: float = 0.1,
        size: float = 32.0,
        rise: float = 0.06,
        map_range: float = 4.0,
        obstacle_range: float = 2.5,
        see_range: float = 2.5,
        margin: float = 0.12,
        tile: float = 0.5,
    ) -> None:
        self.camera, self.res, self.n, self.tile = camera, resolution, int(round(size / resolution)), tile
        self.rise, self.map_range, self.obstacle_range, self.see_range = rise, map_range, obstacle_range, see_range
        self.clearance = _disk((ROBOT_RADIUS + margin) / resolution)
        self.body = _disk(ROBOT_RADIUS / resolution)
        self.origin: np.ndarray | None = None
        shape = (self.n, self.n)
        self.floor, self.obstacle, self.dirt = (np.zeros(shape, np.int32) for _ in range(3))
        self.explored, self.trail = np.zeros(shape, bool), np.zeros(shape, bool)
        self._rays: tuple[torch.Tensor, torch.Tensor] | None = None

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of a point: rows along y, columns along x."""
        return int((y - self.origin[1]) // self.res), int((x - self.origin[0]) // self.res)

    def center(self, row: int, col: int) -> np.ndarray:
        return self.origin + (np.array([col, row]) + 0.5) * self.res

    def _cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat cell indices of (K, 2) points inside the grid."""
        rc = np.floor((xy[:, ::-1] - self.origin[::-1]) / self.res).astype(np.int64)
        inside = ((rc >= 0) & (rc < self.n)).all(axis=1)
        return rc[inside, 0] * self.n + rc[inside, 1]

    def _add(self, grid: np.ndarray, xy: np.ndarray) -> None:
        grid.reshape(-1)[:] += np.bincount(self._cells(xy), minlength=self.n * self.n).astype(np.int32)

    def around(self, x: float, y: float, radius: float) -> tuple[tuple[slice, slice], np.ndarray]:
        """The window of cells around (x, y) and the mask of those whose centres lie within `radius` m of it."""
        r, c = self.cell(x, y)
        k = int(math.ceil(radius / self.res)) + 1
        rows, cols = slice(max(r - k, 0), min(r + k + 1, self.n)), slice(max(c - k, 0), min(c + k + 1, self.n))
        cy = self.origin[1] + (np.arange(rows.start, rows.stop)[:, None] + 0.5) * self.res
        cx = self.origin[0] + (np.arange(cols.start, cols.stop)[None, :] + 0.5) * self.res
        return (rows, cols), (cx - x) ** 2 + (cy - y) ** 2 <= radius**2

    def update(
        self,
        pose: np.ndarray,
        depth: torch.Tensor,
        dirt: torch.Tensor | None = None,
        touched: np.ndarray | None = None,
        cleaned: bool = False,
    ) -> None:
        """Add one step: the pose (x, y, yaw), the newest uint8 depth frame (…, H, W), the newest uint8 dirt frame
        (…, R, W: the image's bottom R rows), the (x, y) where the robot touched an obstacle on this step, if it did,
        and whether it cleaned a spot (the spot's whole tile, up to `tile` m, is then forgotten)."""
        x, y, yaw = (float(v) for v in pose)
        if self.origin is None:
            self.origin = np.array([x, y]) - self.n * self.res / 2
        z = depth.reshape(depth.shape[-2:]).float() * DEPTH_M_PER_BYTE
        if self._rays is None or self._rays[0].shape != z.shape:
            self._rays = camera_rays(*z.shape, self.camera)
        ray_x, ray_y = self._rays
        seen = (z > 0) & (z <= self.map_range)  # 0: closer than the blind range
        floor = seen & (ray_y > 0) & ((ray_y * z - CAMERA_HEIGHT).abs() < self.rise)
        obstacle = seen & (z <= self.obstacle_range) & ((ray_y <= 0) | (ray_y * z < CAMERA_HEIGHT - self.rise))
        right = ray_x * z
        wx, wy = x + z * math.cos(yaw) + right * math.sin(yaw), y + z * math.sin(yaw) - right * math.cos(yaw)
        points = torch.stack([wx, wy], -1).numpy().astype(np.float64)
        self._add(self.floor, points[floor.numpy()])
        self._add(self.obstacle, points[obstacle.numpy()])
        near = floor & (z <= self.see_range)
        self.explored.reshape(-1)[self._cells(points[near.numpy()])] = True
        if dirt is not None:
            frame = dirt.reshape(dirt.shape[-2:])
            spotted = torch.zeros_like(floor)
            spotted[-frame.shape[0] :] = frame > 127
            self._add(self.dirt, points[(spotted & floor).numpy()])
        if touched is not None:
            self.obstacle[self.cell(*touched)] += 10
        window, passed = self.around(x, y, VISIT_RADIUS)
        self.explored[window] |= passed
        window, cleared = self.around(x, y, VISIT_RADIUS + (self.tile if cleaned else 0.0))
        self.dirt[window][cleared] = 0
        window, body = self.around(x, y, ROBOT_RADIUS)
        self.floor[window][body] += BODY_WEIGHT
        self.trail[window] |= body

    def box(self, pad: int = 4) -> tuple[slice, slice]:
        """The cells anything was seen in, and `pad` around them: outside it the map holds nothing."""
        rows, cols = np.nonzero(self.floor | self.obstacle)
        return (
            slice(max(rows.min() - pad, 0), rows.max() + pad + 1),
            slice(max(cols.min() - pad, 0), cols.max() + pad + 1),
        )

    def blocked(self, box: tuple[slice, slice] = (slice(None), slice(None))) -> np.ndarray:
        """Obstacle cells: 2 obstacle points or more, and more than floor points."""
        obstacle = self.obstacle[box]
        return (obstacle >= 2) & (obstacle > self.floor[box])

    def obstacles_near(self, x: float, y: float, radius: float) -> np.ndarray:
        """(M, 2) centres of the obstacle cells within `radius` m of (x, y)."""
        window, near = self.around(x, y, radius)
        rows, cols = np.nonzero(near & self.blocked(window))
        return self.origin + (np.stack([cols + window[1].start, rows + window[0].start], 1) + 0.5) * self.res

    def traversable(self, box: tuple[slice, slice] = (slice(None), slice(None))) -> np.ndarray:
        """Seen floor at least the robot's radius plus the margin from every obstacle cell."""
        return (self.floor[box] > 0) & ~_dilate(self.blocked(box), self.clearance)

    def frontier(
        self, box: tuple[slice, slice] = (slice(None), slice(None)), window: int = 2, min_unexplored: int = 5
    ) -> np.ndarray:
        """Traversable cells with at least `min_unexplored` unexplored, unblocked cells in the (2 window + 1)^2
        square around them: where the robot has not looked yet."""
        unknown = np.pad((~self.explored[box] & ~self.blocked(box)).astype(np.int32), ((window + 1, window),) * 2)
        total = unknown.cumsum(0).cumsum(1)
        k = 2 * window + 1
        n, m = unknown.shape[0] - k, unknown.shape[1] - k
        box_sum = total[k : k + n, k : k + m] - total[:n, k : k + m] - total[k : k + n, :m] + total[:n, :m]
        return self.traversable(box) & (box_sum >= min_unexplored)

    def spots(self, box: tuple[slice, slice] = (slice(None), slice(None))) -> np.ndarray:
        """Cells within reach of a remembered dirt spot (2 dirt points or more): a visit from there cleans it."""
        return _dilate(self.dirt[box] >= 2, _disk((VISIT_RADIUS - 0.1) / self.res))

    def look_again(self) -> None:
        """Start the map over but for the floor seen: FCRNO2 may have missed a spot, or seen an obstacle that is
        not there and walled one in."""
        self.explored[:] = False
        self.obstacle[:] = 0

    def _way_out(self, pose: np.ndarray, box: tuple[slice, slice]) -> np.ndarray:
        """The cells under the robot (it stands there, whatever its map says) and those within `ESCAPE` m of it that
        its body fits in (its radius from every obstacle cell): a robot that slid against a wall stands inside the
        wall's clearance, or in cells its noisy depth or its own contacts marked, and plans its way out over them."""
        near, body = (np.zeros((self.n, self.n), bool) for _ in range(2))
        for mask, radius in ((near, ESCAPE), (body, ROBOT_RADIUS)):
            window, inside = self.around(pose[0], pose[1], radius)
            mask[window] = inside
        return (near[box] & ~_dilate(self.blocked(box), self.body)) | body[box]

    def plan(self, pose: np.ndarray) -> tuple[np.ndarray, str]:
        """The shortest path (K, 2) over traversable floor (and the robot's way out onto it, `_way_out`) to the
        nearest remembered spot, or with none reachable to the nearest frontier cell, and which ("spot", "frontier";
        "" and an empty path when neither is)."""
        box = self.box()
        offset = np.array([box[0].start, box[1].start])
        start = tuple(np.array(self.cell(*pose[:2])) - offset)
        window, near = self.around(pose[0], pose[1], BLIND)
        self.floor[window] += near  # the floor under and just ahead of the camera, which it cannot see
        free = self.traversable(box)
        self.floor[window] -= near
        free |= self._way_out(pose, box)  # the start cell among them
        goals = {"spot": self.spots(box) & free, "frontier": self.frontier(box) & free}
        dist = np.full(free.shape, -1, np.int32)
        dist[start] = 0
        front, found, k = np.zeros_like(free), {}, 0
        front[start] = True
        while front.any() and "spot" not in found:
            for name, goal in goals.items():
                hit = np.argwhere(front & goal)
                if len(hit) and name not in found:
                    found[name] = tuple(hit[0])
            k += 1
            front = _dilate(front, _RING) & free & (dist < 0)
            dist[front] = k
        name = "spot" if "spot" in found else "frontier" if "frontier" in found else ""
        if not name:
            return np.zeros((0, 2)), ""
        return np.array([self.center(*(rc + offset)) for rc in _backtrack(dist, found[name])]), name


class MapMemory:
    """An `OwnMap` kept step by step from what the robot senses: each step's pose (its odometry), newest depth and
    dirt frames, its bumper (a rise of `contact_steps`) and its dirt intake (a fall of `dirt_left`, what a
    vacuum's dirt sensor tells: the robot knows when it has cleaned a spot, not where the others are)."""

    def __init__(self, camera: tuple[int, int]) -> None:
        self.map = OwnMap(camera)
        self.contacts = self.left = self.pose = None

    def observe(self, td: TensorDictBase) -> tuple[np.ndarray, bool, bool]:
        """Add a step's observation `td`: the pose, whether the robot touched an obstacle and whether it cleaned."""
        contacts, left = int(td["contact_steps"]), int(td["dirt_left"])
        pressed = self.contacts is not None and contacts > self.contacts
        cleaned = self.left is not None and left < self.left
        pose = td["pose"].double().numpy()
        touched = self.touched(pose, td) if pressed else None
        self.contacts, self.left, self.pose = contacts, left, pose
        self.map.update(pose, td["depth"], td.get("dirt", None), touched, cleaned)
        return pose, pressed, cleaned

    def touched(self, pose: np.ndarray, td: TensorDictBase) -> np.ndarray:
        """Where the robot touched: the way the step's (v, w) would have taken it and the obstacle did not let it
        (straight ahead when it could not tell), at its radius from its centre; `self.pose` is the step's start."""
        push = integrate(self.pose, *(float(x) for x in td["velocity"]))[:2] - pose[:2]
        if np.hypot(*push) < 1e-3:
            push = np.array([math.cos(pose[2]), math.sin(pose[2])])
        return pose[:2] + push / np.hypot(*push) * (ROBOT_RADIUS + 0.03)


def _backtrack(dist: np.ndarray, goal: tuple[int, int]) -> list[np.ndarray]:
    """Cells from the start (distance 0) to `goal`, down breadth-first distances `dist` (-1: not reached)."""
    cells, (r, c) = [goal], goal
    n, m = dist.shape
    while dist[r, c] > 0:
        r, c = min(
            (
                (r + dr, c + dc)
                for dr, dc in _RING
                if 0 <= r + dr < n and 0 <= c + dc < m and dist[r + dr, c + dc] == dist[r, c] - 1
            ),
            key=lambda rc: abs(rc[0] - r) + abs(rc[1] - c),
        )
        cells.append((r, c))
    return [np.array(rc) for rc in reversed(cells)]
