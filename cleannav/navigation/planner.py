"""The oracle's planning: shortest free-space paths between the dirt spots and a short tour through them.

The distances between every pair of spots come from SciPy's `csgraph.dijkstra` on the free-space grid (one call
for every source at once); a path to the next spot is read back from SciPy's distances as a heap Dijkstra walks it
(its ties broken by the grid's (row, col) order, which the oracle's routes keep); the tour's 2-opt and relocation moves
are scored with numpy, a row of candidate moves at a time (no library does this open-tour local search).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.sparse import csgraph, csr_matrix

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

    def path(self, start: tuple[float, float], goal: tuple[float, float]) -> np.ndarray:
        """(K, 2) waypoints from start to goal through free space (empty if unreachable): the path a textbook Dijkstra
        walks (a binary heap of (distance, row-major index)), read back from SciPy's distances (`parent`)."""
        n, cell = self.space.n, self._nearest_free(*goal)
        source = self._nearest_free(*start)
        dist = csgraph.dijkstra(self.graph, indices=int(source[0]) * n + int(source[1])).reshape(n, n)
        if not np.isfinite(dist[cell]):
            return np.zeros((0, 2))
        cells = [cell]
        while cells[-1] != source:
            cells.append(self.parent(dist, cells[-1]))
        centers = self.space.centers.reshape(n, n, 2)
        return np.array([centers[r, c] for r, c in reversed(cells)] + [list(goal)])

    def parent(self, dist: np.ndarray, cell: tuple[int, int]) -> tuple[int, int]:
        """The cell before `cell` on that Dijkstra's path to it, given the distances from its source: of the neighbours
        whose step reaches `cell`'s distance exactly, the one Dijkstra settles first (least distance, then least
        (row, col)), as its strict improvement keeps the first."""
        n, free, (r, c) = self.space.n, self.space.free, cell
        best = (math.inf, n * n)
        for dr, dc, cost in _MOVES:
            pr, pc = r - dr, c - dc  # a step (dr, dc) from (pr, pc) reaches the cell
            if not (0 <= pr < n and 0 <= pc < n and free[pr, pc]):
                continue
            if dr and dc and not (free[pr + dr, pc] and free[pr, pc + dc]):
                continue
            if dist[pr, pc] + cost * self.space.resolution == dist[r, c]:
                best = min(best, (dist[pr, pc], pr * n + pc))
        return divmod(best[1], n)

    @functools.cached_property
    def graph(self) -> csr_matrix:
        """The free cells' 8-connected grid as a sparse graph (a diagonal step only where both cells beside it are
        free), weighted by the step's length in metres; built once."""
        n, free = self.space.n, self.space.free
        rows, cols = np.nonzero(free)
        sources, targets, weights = [], [], []
        for dr, dc, cost in _MOVES:
            r, c = rows + dr, cols + dc
            ok = (r >= 0) & (r < n) & (c >= 0) & (c < n)
            ok[ok] &= free[r[ok], c[ok]]
            if dr and dc:
                ok[ok] &= free[rows[ok] + dr, cols[ok]] & free[rows[ok], cols[ok] + dc]
            sources.append(rows[ok] * n + cols[ok])
            targets.append(r[ok] * n + c[ok])
            weights.append(np.full(int(ok.sum()), cost * self.space.resolution))
        sources, targets, weights = (np.concatenate(x) for x in (sources, targets, weights))
        return csr_matrix((weights, (sources, targets)), shape=(n * n, n * n))

    def distance_matrix(self, points: np.ndarray) -> np.ndarray:
        """Free-space path lengths between every pair of points (SciPy's Dijkstra from every point at once)."""
        n = self.space.n
        cells = [self._nearest_free(x, y) for x, y in points]
        index = [int(r) * n + int(c) for r, c in cells]
        dist = csgraph.dijkstra(self.graph, directed=True, indices=index)
        return dist[:, index]


def tour_length(order: list[int], matrix: np.ndarray) -> float:
    """Length of the open tour start (index 0) -> order[0] -> order[1] -> ..."""
    path = [0, *order]
    return float(sum(matrix[a, b] for a, b in zip(path, path[1:])))


def _first_reversal(path: np.ndarray, matrix: np.ndarray) -> tuple[int, int] | None:
    """The first 2-opt move, in (i, j) order, that shortens the open tour `path` (0, then the order) by more than
    1e-9: reversing order[i..j]. Each row of moves is scored at once: the two edges it replaces, and its inner
    edges run backwards (the matrix may differ from its transpose by rounding)."""
    m = len(path) - 1
    forward = matrix[path[:-1], path[1:]]
    backward = matrix[path[1:], path[:-1]]
    inner = np.concatenate([[0.0], np.cumsum(backward - forward)])
    for i in range(m - 1):
        a, b = path[i], path[i + 1]
        ends = path[i + 2 : m + 1]  # path[j + 1] for j = i + 1 .. m - 1
        after = np.append(path[i + 3 : m + 1], -1)  # path[j + 2], none past the end
        delta = matrix[a, ends] - matrix[a, b] + inner[i + 2 : m + 1] - inner[i + 1]
        tail = after >= 0
        delta[tail] += matrix[b, after[tail]] - matrix[ends[tail], after[tail]]
        better = np.flatnonzero(delta < -1e-9)
        if len(better):
            return i, i + 1 + int(better[0])
    return None


def _first_relocation(path: np.ndarray, matrix: np.ndarray) -> tuple[int, int] | None:
    """The first relocation, in (i, j) order, that shortens the tour by more than 1e-9: order[i] taken out and put
    back before the j-th spot of the rest (j = len - 1: at the end)."""
    m = len(path) - 1
    for i in range(m):
        p = i + 1
        x = path[p]
        rest = np.delete(path, p)
        removed = -matrix[path[p - 1], x]
        if p < m:
            removed += matrix[path[p - 1], path[p + 1]] - matrix[x, path[p + 1]]
        before, nxt = rest[:m], np.append(rest[1:], -1)  # insertion j: between rest[j] and rest[j + 1]
        delta = removed + matrix[before, x]
        inside = nxt >= 0
        delta[inside] += matrix[x, nxt[inside]] - matrix[before[inside], nxt[inside]]
        delta[i] = np.inf  # j = i puts it back where it was
        better = np.flatnonzero(delta < -1e-9)
        if len(better):
            return i, int(better[0])
    return None


def plan_tour(matrix: np.ndarray) -> list[int]:
    """An open tour from point 0 through all the others: nearest neighbour, then 2-opt and relocation
    moves until neither shortens it (the open tour's 2-opt alone misses moving one spot elsewhere): each round
    takes the first shortening move, every 2-opt reversal in (i, j) order before any relocation."""
    left, order, here = set(range(1, len(matrix))), [], 0
    while left:
        here = min(left, key=lambda j: matrix[here, j])
        order.append(here)
        left.remove(here)
    while True:
        path = np.array([0, *order])
        move = _first_reversal(path, matrix)
        if move is not None:
            i, j = move
            order = order[:i] + order[i : j + 1][::-1] + order[j + 1 :]
            continue
        move = _first_relocation(path, matrix)
        if move is None:
            return order
        i, j = move
        rest = order[:i] + order[i + 1 :]
        order = rest[:j] + [order[i]] + rest[j:]
