"""Procedural rooms: a seeded generator of valid worlds in the shipped format (rooms the robot has never seen).

A room is 6-12 m a side with 3-14 obstacles of every shape (random sizes, yaws, heights and colours), its
own wall and floor colours, 11-25 dirt spots on free floor tiles and a free start pose. What makes a room
fair is checked by search, not guessed: every dirt tile is reachable from the start through passages at
least `PASSAGE` wide (a flood fill of the free space for a disc of that diameter) and the world passes
`parse_world`'s own checks. A draw that fails is redrawn from the same generator, so a seed always gives
the same room. That the map-knowing oracle (`cleannav.evaluation`, which this package does not import)
finishes a room is checked by tests: every room of the unseen suite and a sample of seeds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from envs.geometry import FreeSpace
from envs.world import VISIT_RADIUS, World, WorldError, parse_world

PASSAGE = 0.5
"""Metres: the narrowest gap a dirt spot may lie behind, the robot's 0.36 m and 7 cm either side to turn."""
MAX_DRAWS = 100


@dataclasses.dataclass(frozen=True)
class RoomSpec:
    """The ranges rooms are drawn from (inclusive); sizes are whole tiles of `tile` metres."""

    size: tuple[float, float] = (6.0, 12.0)
    obstacles: tuple[int, int] = (3, 14)
    dirt: tuple[int, int] = (11, 25)
    tile: float = 0.5


def _color(rng: np.random.Generator, low: float, high: float) -> list[float]:
    return [round(float(c), 3) for c in rng.uniform(low, high, 3)]


def _obstacle(rng: np.random.Generator, half: float) -> dict:
    """One obstacle mapping of a random shape, size, yaw, height and colour, inside the room."""
    shape = ["box", "cylinder", "prism"][int(rng.integers(3))]
    common = {"height": round(float(rng.uniform(0.3, 1.0)), 2), "color": _color(rng, 0.1, 0.9)}
    if shape == "box":
        size = [round(float(rng.uniform(0.3, 1.6)), 2), round(float(rng.uniform(0.3, 1.0)), 2)]
        reach, extra = math.hypot(*size) / 2, {"size": size, "yaw": round(float(rng.uniform(-math.pi, math.pi)), 3)}
    elif shape == "cylinder":
        radius = round(float(rng.uniform(0.15, 0.6)), 2)
        reach, extra = radius, {"radius": radius}
    else:
        side = round(float(rng.uniform(0.4, 1.3)), 2)
        reach, extra = side / math.sqrt(3), {"side": side, "yaw": round(float(rng.uniform(-math.pi, math.pi)), 3)}
    x, y = (round(float(v), 2) for v in rng.uniform(-half + reach, half - reach, 2))
    return {"shape": shape, "x": x, "y": y, **extra, **common}


def _draw(rng: np.random.Generator, spec: RoomSpec, name: str) -> dict | None:
    """One candidate room as a world mapping, or None when its free floor cannot hold the dirt."""
    tiles = np.arange(spec.size[0], spec.size[1] + 1e-9, spec.tile)
    size = float(tiles[int(rng.integers(len(tiles)))])
    half = size / 2
    obstacles = [_obstacle(rng, half) for _ in range(int(rng.integers(spec.obstacles[0], spec.obstacles[1] + 1)))]
    x, y = (round(float(v), 2) for v in rng.uniform(-half + 0.5, half - 0.5, 2))
    raw = {
        "name": name,
        "size": size,
        "tile": spec.tile,
        "start": {"x": x, "y": y, "yaw": "random"},
        "wall_color": _color(rng, 0.45, 0.95),
        "floor_color": _color(rng, 0.55, 0.95),
        "obstacles": obstacles,
        "dirt": [],
    }
    try:
        empty = parse_world(raw, source=name)  # the start free and every obstacle inside the room
    except WorldError:
        return None
    space = FreeSpace(empty, PASSAGE / 2)
    if not space.can_reach(x, y):
        return None
    free = [empty.tile_center(c, r) for c in range(empty.tiles_per_side) for r in range(empty.tiles_per_side)]
    free = [(cx, cy) for cx, cy in free if math.hypot(cx - x, cy - y) >= VISIT_RADIUS and space.can_reach(cx, cy)]
    count = int(rng.integers(spec.dirt[0], spec.dirt[1] + 1))
    if len(free) < count:
        return None
    chosen = sorted(rng.choice(len(free), size=count, replace=False))
    raw["dirt"] = [[float(free[i][0]), float(free[i][1])] for i in chosen]
    return raw


def first_valid(draw: Callable[[], dict | None], name: str, what: str) -> World:
    """The first of up to `MAX_DRAWS` candidates of `draw` (a world mapping, or None when it fails a check) as a
    `World` named `name`; `what` says in the error which generator ran out of draws."""
    for _ in range(MAX_DRAWS):
        raw = draw()
        if raw is not None:
            return parse_world(raw, source=name)
    raise RuntimeError(f"{what}: no valid one in {MAX_DRAWS} draws")


def generate_room(seed: int, spec: RoomSpec = RoomSpec(), name: str | None = None) -> World:
    """The room of `seed`: always the same one, always valid (redrawn until it is)."""
    rng = np.random.default_rng([seed, 0xC1EA4])
    name = name or f"room_{seed}"
    return first_valid(lambda: _draw(rng, spec, name), name, f"procedural room {seed} of {spec}")
