"""Apartments: a seeded generator of multi-room homes in the shipped world format (a square outline, its rooms made
by interior walls with doorways, furniture against the walls and in the open, dirt gathered along the walls).

An apartment is 10-16 m a side, split into 2-4 rooms by walls 0.1-0.2 m thick (boxes of the walls' colour, as tall
as the outer walls), each with one doorway 0.8-1.1 m wide. Against the walls stand sofas, desks and shelves; in the
open, tables, chairs, plants and side tables: boxes, cylinders and prisms. The 15-30 dirt spots favour the floor
along the walls (three times as likely) and the corners (six times), where homes gather dust. As for the procedural
rooms (`envs.procedural`), what makes an apartment fair is checked by search: both sides of every doorway and every
dirt spot are reachable from the start through passages at least `PASSAGE` wide; a draw that fails is redrawn from
the same generator, so a seed always gives the same home. Tests check that the oracle finishes every room of the
apartments suite.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from envs.geometry import FreeSpace
from envs.procedural import PASSAGE, first_valid
from envs.world import VISIT_RADIUS, World, WorldError, parse_world

WALL_HEIGHT = 2.5
"""Interior walls stand as tall as the outer ones (`envs.scene.WALL_HEIGHT`)."""
NEAR_WALL = 0.6
"""Metres: a tile whose centre lies this close to a room's wall counts as along the wall (two walls: a corner)."""
DOOR_CLEARANCE = 1.0
"""Metres kept free of furniture around every doorway's centre."""
ALONG_WALL_WEIGHT, CORNER_WEIGHT = 3.0, 6.0


@dataclasses.dataclass(frozen=True)
class ApartmentSpec:
    """The ranges apartments are drawn from (inclusive); sizes are whole tiles of `tile` metres."""

    size: tuple[float, float] = (10.0, 16.0)
    rooms: tuple[int, int] = (2, 4)
    wall: tuple[float, float] = (0.1, 0.2)
    door: tuple[float, float] = (0.8, 1.1)
    against_walls: tuple[int, int] = (3, 8)
    in_open: tuple[int, int] = (2, 7)
    dirt: tuple[int, int] = (15, 30)
    tile: float = 0.5

    def __post_init__(self) -> None:
        checks = {
            "size": 6.0 <= self.size[0] <= self.size[1] <= 30.0,
            "rooms": 1 <= self.rooms[0] <= self.rooms[1] <= 6,
            "wall": 0.05 <= self.wall[0] <= self.wall[1] <= 0.5,
            "door": PASSAGE + 0.2 <= self.door[0] <= self.door[1] <= 2.0,
            "against_walls": 0 <= self.against_walls[0] <= self.against_walls[1] <= 20,
            "in_open": 0 <= self.in_open[0] <= self.in_open[1] <= 20,
            "dirt": 1 <= self.dirt[0] <= self.dirt[1] <= 100,
            "tile": 0.1 <= self.tile <= 1.0,
        }
        bad = next((key for key, ok in checks.items() if not ok), None)
        if bad:
            raise ValueError(
                f"apartments.{bad}: {getattr(self, bad)} is out of range (size 6-30 m, rooms 1-6, wall 0.05-0.5 m, "
                f"door {PASSAGE + 0.2}-2 m, up to 20 pieces of furniture each, dirt 1-100, tile 0.1-1 m; "
                f"each as low <= high)"
            )


@dataclasses.dataclass(frozen=True)
class Rect:
    """A room's free floor between its walls' faces."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def area(self) -> float:
        return (self.x1 - self.x0) * (self.y1 - self.y0)

    def holds(self, x: float, y: float) -> bool:
        return self.x0 < x < self.x1 and self.y0 < y < self.y1


def _r(value: float) -> float:
    return round(float(value), 3)


def _color(rng: np.random.Generator, low: float, high: float) -> list[float]:
    return [_r(c) for c in rng.uniform(low, high, 3)]


def _box(x: float, y: float, length: float, width: float, yaw: float, height: float, color: list[float]) -> dict:
    size = [_r(length), _r(width)]
    return {"shape": "box", "x": _r(x), "y": _r(y), "size": size, "yaw": _r(yaw), "height": _r(height), "color": color}


def _split(rng: np.random.Generator, rooms: list[Rect], spec: ApartmentSpec, color: list[float]):
    """Split the largest room across its longer side: the wall's boxes (a doorway left open), the two rooms, and the
    doorway's centre and its wall's axis (0: the wall runs along x)."""
    rect = max(rooms, key=lambda r: r.area)
    thick, door = rng.uniform(*spec.wall), rng.uniform(*spec.door)
    along_x = (rect.x1 - rect.x0) < (rect.y1 - rect.y0)  # a tall room gets a wall along x
    lo, hi = (rect.x0, rect.x1) if along_x else (rect.y0, rect.y1)
    c_lo, c_hi = (rect.y0, rect.y1) if along_x else (rect.x0, rect.x1)
    at = c_lo + (c_hi - c_lo) * rng.uniform(0.35, 0.65)
    if min(at - c_lo, c_hi - at) < 2.0 or hi - lo < door + 1.0:
        return None
    middle = rng.uniform(lo + door / 2 + 0.3, hi - door / 2 - 0.3)
    boxes = []
    for a, b in ((lo + 0.01, middle - door / 2), (middle + door / 2, hi - 0.01)):  # 1 cm short of the walls it meets
        if b - a > 0.02:
            centre = (a + b) / 2
            x, y, yaw = (centre, at, 0.0) if along_x else (at, centre, math.pi / 2)
            boxes.append(_box(x, y, b - a, thick, yaw, WALL_HEIGHT, color))
    if along_x:
        parts = [Rect(rect.x0, rect.y0, rect.x1, at - thick / 2), Rect(rect.x0, at + thick / 2, rect.x1, rect.y1)]
        doorway = (middle, at, 0)
    else:
        parts = [Rect(rect.x0, rect.y0, at - thick / 2, rect.y1), Rect(at + thick / 2, rect.y0, rect.x1, rect.y1)]
        doorway = (at, middle, 1)
    rooms.remove(rect)
    rooms.extend(parts)
    return boxes, doorway


AGAINST_WALLS = {  # name: (length range, depth range, height range)
    "sofa": ((1.6, 2.2), (0.8, 0.95), (0.6, 0.9)),
    "desk": ((1.0, 1.6), (0.5, 0.8), (0.7, 0.8)),
    "shelf": ((0.8, 1.8), (0.3, 0.45), (1.0, 2.0)),
}


def _against_wall(rng: np.random.Generator, rect: Rect) -> tuple[dict, tuple[float, float, float, float]] | None:
    """A sofa, desk or shelf with its back to one of `rect`'s walls, and its footprint's bounds."""
    name = list(AGAINST_WALLS)[int(rng.integers(len(AGAINST_WALLS)))]
    length, depth, height = (rng.uniform(*r) for r in AGAINST_WALLS[name])
    side = int(rng.integers(4))  # 0 bottom, 1 top, 2 left, 3 right
    span = (rect.x0, rect.x1) if side < 2 else (rect.y0, rect.y1)
    if span[1] - span[0] < length + 0.2:
        return None
    along = rng.uniform(span[0] + length / 2 + 0.05, span[1] - length / 2 - 0.05)
    off = depth / 2 + 0.02
    x, y = {
        0: (along, rect.y0 + off),
        1: (along, rect.y1 - off),
        2: (rect.x0 + off, along),
        3: (rect.x1 - off, along),
    }[side]
    half = (length / 2, depth / 2) if side < 2 else (depth / 2, length / 2)
    piece = _box(x, y, length, depth, 0.0 if side < 2 else math.pi / 2, height, _color(rng, 0.1, 0.85))
    return piece, (x - half[0], x + half[0], y - half[1], y + half[1])


def _in_open(rng: np.random.Generator, rect: Rect, kind: str) -> tuple[dict, tuple[float, float, float, float]] | None:
    """A table, chair, plant or side table (`kind`) standing free in `rect`, 0.6 m or more from its walls."""
    color = _color(rng, 0.1, 0.85)
    if kind == "table":
        length, width = rng.uniform(0.8, 1.6), rng.uniform(0.6, 1.0)
        shape = {"size": [_r(length), _r(width)], "yaw": _r(rng.uniform(-math.pi, math.pi))}
        reach, height, name = math.hypot(length, width) / 2, rng.uniform(0.7, 0.8), "box"
    elif kind == "chair":
        side = rng.uniform(0.4, 0.5)
        shape, reach, height, name = (
            {"size": [_r(side), _r(side)], "yaw": _r(rng.uniform(-math.pi, math.pi))},
            side / math.sqrt(2),
            rng.uniform(0.45, 0.9),
            "box",
        )
    elif kind == "plant":
        radius = rng.uniform(0.15, 0.3)
        shape, reach, height, name = {"radius": _r(radius)}, radius, rng.uniform(0.4, 1.2), "cylinder"
    elif kind == "round_table":
        radius = rng.uniform(0.35, 0.6)
        shape, reach, height, name = {"radius": _r(radius)}, radius, rng.uniform(0.7, 0.8), "cylinder"
    else:  # a side table with a triangular top
        side = rng.uniform(0.4, 0.8)
        shape, reach, height, name = (
            {"side": _r(side), "yaw": _r(rng.uniform(-math.pi, math.pi))},
            side / math.sqrt(3),
            rng.uniform(0.4, 0.7),
            "prism",
        )
    margin = reach + 0.6
    if rect.x1 - rect.x0 < 2 * margin or rect.y1 - rect.y0 < 2 * margin:
        return None
    x, y = rng.uniform(rect.x0 + margin, rect.x1 - margin), rng.uniform(rect.y0 + margin, rect.y1 - margin)
    piece = {"shape": name, "x": _r(x), "y": _r(y), **shape, "height": _r(height), "color": color}
    return piece, (x - reach, x + reach, y - reach, y + reach)


OPEN_KINDS = ("table", "chair", "plant", "round_table", "side_table")


def _fits(bounds, placed: list, doorways: list, gap: float = 0.1) -> bool:
    """Whether a footprint's bounds keep `gap` from every placed piece's and `DOOR_CLEARANCE` from every doorway."""
    x0, x1, y0, y1 = bounds
    for a0, a1, b0, b1 in placed:
        if x0 < a1 + gap and a0 < x1 + gap and y0 < b1 + gap and b0 < y1 + gap:
            return False
    for dx, dy, _ in doorways:
        if math.hypot(max(x0 - dx, 0, dx - x1), max(y0 - dy, 0, dy - y1)) < DOOR_CLEARANCE:
            return False
    return True


def _furnish(rng: np.random.Generator, rooms: list[Rect], doorways: list, spec: ApartmentSpec) -> list[dict]:
    """Furniture against the walls, then in the open (a plant and a side table first: every shape in each home)."""
    placed, pieces = [], []
    wanted = int(rng.integers(spec.against_walls[0], spec.against_walls[1] + 1))
    opens = int(rng.integers(spec.in_open[0], spec.in_open[1] + 1))
    drawn_kinds = [OPEN_KINDS[int(rng.integers(len(OPEN_KINDS)))] for _ in range(max(0, opens - 2))]
    kinds = ["plant", "side_table"][:opens] + drawn_kinds
    tries = [("wall", None)] * wanted + [("open", kind) for kind in kinds]
    for where, kind in tries:
        for _ in range(20):
            rect = rooms[int(rng.integers(len(rooms)))]
            drawn = _against_wall(rng, rect) if where == "wall" else _in_open(rng, rect, kind)
            if drawn is not None and _fits(drawn[1], placed, doorways):
                pieces.append(drawn[0])
                placed.append(drawn[1])
                break
    return pieces


def _dirt(rng: np.random.Generator, world: World, rooms: list[Rect], space: FreeSpace, count: int) -> list | None:
    """`count` spots on reachable free tiles, along the walls three times and in corners six times as likely."""
    tiles, weights = [], []
    for col in range(world.tiles_per_side):
        for row in range(world.tiles_per_side):
            x, y = world.tile_center(col, row)
            rect = next((r for r in rooms if r.holds(x, y)), None)
            if rect is None or math.hypot(x - world.start.x, y - world.start.y) < VISIT_RADIUS:
                continue
            if not space.can_reach(x, y):
                continue
            near_x = min(x - rect.x0, rect.x1 - x) < NEAR_WALL
            near_y = min(y - rect.y0, rect.y1 - y) < NEAR_WALL
            tiles.append((x, y))
            weights.append(CORNER_WEIGHT if near_x and near_y else ALONG_WALL_WEIGHT if near_x or near_y else 1.0)
    if len(tiles) < count:
        return None
    p = np.asarray(weights) / np.sum(weights)
    chosen = sorted(rng.choice(len(tiles), size=count, replace=False, p=p))
    return [[float(tiles[i][0]), float(tiles[i][1])] for i in chosen]


def _draw(rng: np.random.Generator, spec: ApartmentSpec, name: str) -> dict | None:
    """One candidate apartment as a world mapping, or None when it fails a check."""
    sizes = np.arange(spec.size[0], spec.size[1] + 1e-9, spec.tile)
    size = float(sizes[int(rng.integers(len(sizes)))])
    half = size / 2
    wall_color = _color(rng, 0.55, 0.95)
    rooms, walls, doorways = [Rect(-half, -half, half, half)], [], []
    for _ in range(int(rng.integers(spec.rooms[0], spec.rooms[1] + 1)) - 1):
        split = _split(rng, rooms, spec, wall_color)
        if split is None:
            return None
        walls += split[0]
        doorways.append(split[1])
    furniture = _furnish(rng, rooms, doorways, spec)
    home = rooms[int(rng.integers(len(rooms)))]
    x, y = (_r(rng.uniform(lo + 0.5, hi - 0.5)) for lo, hi in ((home.x0, home.x1), (home.y0, home.y1)))
    raw = {
        "name": name,
        "size": size,
        "tile": spec.tile,
        "start": {"x": x, "y": y, "yaw": "random"},
        "wall_color": wall_color,
        "floor_color": _color(rng, 0.55, 0.95),
        "obstacles": walls + furniture,
        "dirt": [],
    }
    try:
        empty = parse_world(raw, source=name)
    except WorldError:
        return None
    space = FreeSpace(empty, PASSAGE / 2)
    sides = [(dx + s * 0.6 * (axis == 1), dy + s * 0.6 * (axis == 0)) for dx, dy, axis in doorways for s in (-1, 1)]
    if not space.can_reach(x, y) or not all(space.can_reach(px, py) for px, py in sides):
        return None
    dirt = _dirt(rng, empty, rooms, space, int(rng.integers(spec.dirt[0], spec.dirt[1] + 1)))
    if dirt is None:
        return None
    raw["dirt"] = dirt
    return raw


def generate_apartment(seed: int, spec: ApartmentSpec = ApartmentSpec(), name: str | None = None) -> World:
    """The apartment of `seed`: always the same one, always valid (redrawn until it is)."""
    rng = np.random.default_rng([seed, 0xA9A27])
    name = name or f"apartment_{seed}"
    return first_valid(lambda: _draw(rng, spec, name), name, f"apartment {seed} of {spec}")
