"""The oracle's planning: shortest free-space paths between the dirt spots and a short tour through them.

Hand-written: grid Dijkstra and a 2-opt tour over a dozen points; no well-kept library in the stack
does this (no scipy or networkx dependency for one planner).
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from envs.geometry import FreeSpace
from envs.world import ROBOT_RADIUS, World

MARGIN = 0.08
"""Extra clearance the planned paths keep from walls and obstacles, beyond the robot's radius."""
RESOLUTION = 0.1
_MOVES = [(dr, dc, math.hypot(dr, dc)) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


class Planner:
    """Shortest paths for the robot's centre on a free-space grid of the world.

    Paths keep `margin` beyond the robot's radius where the room allows it; where no cell is that far
    from everything (a crowded room), they keep the robot's radius only.
    """

    def __init__(self, world: World, margin: float = MARGIN, resolution: float = RESOLUTION) -> None:
        self.space = FreeSpace(world, ROBOT_RADIUS + margin, resolution)
        if not self.space.free.any():
            self.space = FreeSpace(world, ROBOT_RADIUS, resolution)
        if not self.space.free.any():
            raise ValueError(
                f"world {world.name!r} ({world.path}): the oracle finds no free floor where the "
                f"robot (radius {ROBOT_RADIUS} m) fits on a {resolution} m grid"
            )

    def _nearest_free(self, x: float, y: float) -> tuple[int, int]:
        cell = self.space.cell(x, y)
        if self.space.free[cell]:
            return cell
        free = np.argwhere(self.space.free)
        return tuple(free[np.abs(free - np.array(cell)).sum(axis=1).argmin()])

    def dijkstra(self, x: float, y: float) -> tuple[np.ndarray, dict]:
        """Distances (m) from a point to every free cell, and each cell's predecessor. The grid is walked as flat
        Python lists (a cell's index r * n + c, which orders ties as its (row, col) would): numpy's per-element
        indexing would cost most of the time."""
        n, free = self.space.n, self.space.free.ravel().tolist()
        steps = [(dr, dc, dr * n + dc, cost * self.space.resolution) for dr, dc, cost in _MOVES]
        dist = [math.inf] * (n * n)
        source = self._nearest_free(x, y)
        start = int(source[0]) * n + int(source[1])
        dist[start] = 0.0
        parent: dict = {source: None}
        heap = [(0.0, start)]
        while heap:
            d, i = heapq.heappop(heap)
            if d > dist[i]:
                continue
            r, c = divmod(i, n)
            for dr, dc, di, step in steps:
                nr, nc, j = r + dr, c + dc, i + di
                if not (0 <= nr < n and 0 <= nc < n and free[j]):
                    continue
                if dr and dc and not (free[i + dr * n] and free[i + dc]):
                    continue
                nd = d + step
                if nd < dist[j]:
                    dist[j], parent[(nr, nc)] = nd, (r, c)
                    heapq.heappush(heap, (nd, j))
        return np.array(dist).reshape(n, n), parent

    def path(self, start: tuple[float, float], goal: tuple[float, float]) -> np.ndarray:
        """(K, 2) waypoints from start to goal through free space (empty if unreachable)."""
        dist, parent = self.dijkstra(*start)
        cell = self._nearest_free(*goal)
        if not np.isfinite(dist[cell]):
            return np.zeros((0, 2))
        cells = []
        while cell is not None:
            cells.append(cell)
            cell = parent[cell]
        centers = self.space.centers.reshape(self.space.n, self.space.n, 2)
        return np.array([centers[r, c] for r, c in reversed(cells)] + [list(goal)])

    def distance_matrix(self, points: np.ndarray) -> np.ndarray:
        """Free-space path lengths between every pair of points."""
        matrix = np.zeros((len(points), len(points)))
        for i, (x, y) in enumerate(points):
            dist, _ = self.dijkstra(x, y)
            for j, (u, v) in enumerate(points):
                matrix[i, j] = dist[self._nearest_free(u, v)]
        return matrix


def tour_length(order: list[int], matrix: np.ndarray) -> float:
    """Length of the open tour start (index 0) -> order[0] -> order[1] -> ..."""
    path = [0, *order]
    return float(sum(matrix[a, b] for a, b in zip(path, path[1:])))


def _neighbours(order: list[int]):
    """Every 2-opt reversal and every single-spot relocation of an open tour."""
    for i in range(len(order) - 1):
        for j in range(i + 1, len(order)):
            yield order[:i] + order[i : j + 1][::-1] + order[j + 1 :]
    for i in range(len(order)):
        rest = order[:i] + order[i + 1 :]
        for j in range(len(order)):
            if j != i:
                yield rest[:j] + [order[i]] + rest[j:]


def plan_tour(matrix: np.ndarray) -> list[int]:
    """An open tour from point 0 through all the others: nearest neighbour, then 2-opt and relocation
    moves until neither shortens it (the open tour's 2-opt alone misses moving one spot elsewhere)."""
    left, order, here = set(range(1, len(matrix))), [], 0
    while left:
        here = min(left, key=lambda j: matrix[here, j])
        order.append(here)
        left.remove(here)
    best = tour_length(order, matrix)
    improved = True
    while improved:
        improved = False
        for candidate in _neighbours(order):
            length = tour_length(candidate, matrix)
            if length < best - 1e-9:
                order, best, improved = candidate, length, True
                break
    return order
