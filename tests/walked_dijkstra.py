"""The textbook Dijkstra that the planner's SciPy paths are checked against: a binary heap of (distance, cell),
cells as flat row-major indices, a strictly shorter distance replacing a cell's parent."""

from __future__ import annotations

import heapq
import math

import numpy as np

from cleannav.navigation.planner import _MOVES, Planner


def walked_dijkstra(
    planner: Planner, x: float, y: float, goal: tuple[int, int] | None = None
) -> tuple[np.ndarray, dict]:
    """Distances (m) from a point to every free cell of `planner`'s grid, and each cell's parent; with `goal` it
    stops once the goal is settled."""
    n, free = planner.space.n, planner.space.free.ravel().tolist()
    steps = [(dr, dc, dr * n + dc, cost * planner.space.resolution) for dr, dc, cost in _MOVES]
    dist = [math.inf] * (n * n)
    source = planner._nearest_free(x, y)
    start = int(source[0]) * n + int(source[1])
    dist[start] = 0.0
    parent: dict = {source: None}
    heap = [(0.0, start)]
    stop = None if goal is None else int(goal[0]) * n + int(goal[1])
    while heap:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        if i == stop:
            break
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


def walked_path(planner: Planner, start: tuple[float, float], goal: tuple[float, float]) -> list[tuple[int, int]]:
    """The cells of the walked Dijkstra's path from start to the goal's nearest free cell."""
    cell = planner._nearest_free(*goal)
    _, parent = walked_dijkstra(planner, *start, goal=cell)
    cells = []
    while cell is not None:
        cells.append(cell)
        cell = parent[cell]
    return cells[::-1]
