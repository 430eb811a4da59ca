"""World files: the room, its obstacles, the robot's start and the dirt spots (paper Section IV-B).

A world is a YAML file; coordinates in metres, origin at the room centre, x east, y north, yaw in
radians. `load_world` validates it and returns a frozen `World`; every problem raises `WorldError`
naming the file and the key path (``obstacles[3].radius``).
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from pathlib import Path
from typing import Any, Union

import numpy as np
import yaml

from envs import geometry

ROBOT_RADIUS = 0.18
"""TurtleBot 2 base radius in metres (the Kobuki base: 0.176 m, rounded up)."""
VISIT_RADIUS = 0.5
"""A dirt spot is visited when the robot's centre comes within 0.5 m of its centre (Section III-G)."""

MAX_FILE_BYTES = 1 << 20
"""A world file is a few kB; a larger one is refused before it is parsed (the YAML parser's memory)."""
MAX_ROOM_SIZE = 30.0
"""Rooms up to 30 m a side (the paper's are 10 m): the free-space search and the floor texture grow with it."""
MAX_TILES_PER_SIDE = 200
MAX_OBSTACLES, MAX_DIRT = 100, 500
MAX_NAME = 100
NAME = re.compile(rf"[A-Za-z0-9_-][A-Za-z0-9._-]{{0,{MAX_NAME - 1}}}")
"""A world's name: a suite writes its files in a folder of that name, so no path separators, no leading dot."""
WALL_COLOR = (0.78, 0.80, 0.86)
FLOOR_COLOR = (205 / 255, 198 / 255, 184 / 255)
"""The walls' and the floor tiles' colours when a world file names none (the shipped worlds)."""
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

WORLDS_DIR = Path(__file__).parent / "worlds"


class WorldError(ValueError):
    """A world file that cannot be used; the message names the file and the key path."""


@dataclasses.dataclass(frozen=True)
class Box:
    """A box obstacle; `size` is its (length along yaw, width) footprint."""

    x: float
    y: float
    size: tuple[float, float]
    yaw: float = 0.0
    height: float = 0.5
    color: tuple[float, float, float] = (0.25, 0.4, 0.7)


@dataclasses.dataclass(frozen=True)
class Cylinder:
    """An upright cylinder obstacle."""

    x: float
    y: float
    radius: float
    height: float = 0.5
    color: tuple[float, float, float] = (0.7, 0.3, 0.25)


@dataclasses.dataclass(frozen=True)
class Prism:
    """An upright prism whose footprint is an equilateral triangle of side `side`."""

    x: float
    y: float
    side: float
    yaw: float = 0.0
    height: float = 0.5
    color: tuple[float, float, float] = (0.3, 0.6, 0.35)


Obstacle = Union[Box, Cylinder, Prism]


@dataclasses.dataclass(frozen=True)
class Start:
    """The robot's start; `yaw=None` means a new random yaw each episode."""

    x: float
    y: float
    yaw: float | None


@dataclasses.dataclass(frozen=True)
class World:
    """A validated world: a square room with walls on all four sides."""

    name: str
    size: float
    tile: float
    start: Start
    obstacles: tuple[Obstacle, ...]
    dirt: tuple[tuple[float, float], ...]
    path: Path | None = None
    wall_color: tuple[float, float, float] = WALL_COLOR
    floor_color: tuple[float, float, float] = FLOOR_COLOR

    @property
    def tiles_per_side(self) -> int:
        return int(round(self.size / self.tile))

    def tile_index(self, x: float, y: float) -> tuple[int, int]:
        """(column, row) of the floor tile holding the point."""
        n = self.tiles_per_side
        col = min(int(math.floor((x + self.size / 2) / self.tile)), n - 1)
        row = min(int(math.floor((y + self.size / 2) / self.tile)), n - 1)
        return col, row

    def tile_center(self, col: int, row: int) -> tuple[float, float]:
        return (-self.size / 2 + (col + 0.5) * self.tile, -self.size / 2 + (row + 0.5) * self.tile)

    @property
    def dirt_centers(self) -> np.ndarray:
        """(N, 2) centres of the dirt tiles: a spot covers the tile holding its point."""
        centers = [self.tile_center(*self.tile_index(x, y)) for x, y in self.dirt]
        return np.asarray(centers, dtype=np.float64).reshape(-1, 2)

    def with_dirt(self, dirt: list[tuple[float, float]]) -> "World":
        return dataclasses.replace(self, dirt=tuple((float(x), float(y)) for x, y in dirt))


_OBSTACLE_KEYS = {
    "box": ({"shape", "x", "y", "size"}, {"yaw", "height", "color"}),
    "cylinder": ({"shape", "x", "y", "radius"}, {"height", "color"}),
    "prism": ({"shape", "x", "y", "side"}, {"yaw", "height", "color"}),
}
_TOP_KEYS = ({"start", "obstacles", "dirt"}, {"name", "size", "tile", "wall_color", "floor_color"})


def resolve_world_path(world: str | Path) -> Path:
    """A shipped world by name (``train``, ``test``) or any world file by path."""
    path = Path(world)
    if path.suffix not in (".yaml", ".yml") and not path.exists():
        path = WORLDS_DIR / f"{world}.yaml"
    return path


def load_world(path: str | Path) -> World:
    """Read and validate a world file (a name of a shipped world also works)."""
    path = resolve_world_path(path)
    try:
        if path.exists() and not path.is_file():
            raise WorldError(f"{path}: not a regular file (a folder, a pipe or a device), so not a world file")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise WorldError(f"{path}: the file has {size:,} bytes; a world file has at most {MAX_FILE_BYTES:,}")
        with path.open("rb") as file:
            data = file.read(MAX_FILE_BYTES + 1)  # no further than the limit, whatever the size said
        if len(data) > MAX_FILE_BYTES:
            raise WorldError(f"{path}: the file has more than {MAX_FILE_BYTES:,} bytes, the most a world file has")
        text = data.decode("utf-8")
    except OSError as err:
        raise WorldError(f"{path}: cannot read world file ({err.strerror or err})") from err
    except UnicodeDecodeError as err:
        raise WorldError(
            f"{path}: not a text (UTF-8) file, so not a world file ({err.reason} at byte {err.start})"
        ) from err
    try:
        raw = yaml.load(text, Loader=_LOADER)  # a safe loader: plain data only
    except yaml.YAMLError as err:
        raise WorldError(f"{path}: not valid YAML ({err})") from err
    return parse_world(raw, source=path)


def parse_world(raw: Any, source: Path | str = "<world>") -> World:
    """Validate an already-parsed world mapping; errors name `source` and the key path."""
    check = _Checker(str(source))
    check.mapping(raw, "", *_TOP_KEYS)
    size = check.positive(raw.get("size", 10.0), "size")
    if size > MAX_ROOM_SIZE:
        check.fail("size", f"{size} m is larger than the largest room, {MAX_ROOM_SIZE} m a side")
    tile = check.positive(raw.get("tile", 0.5), "tile")
    if size / tile > MAX_TILES_PER_SIDE + 1e-6:
        check.fail("tile", f"{tile} m makes {size / tile:.0f} tiles a side; at most {MAX_TILES_PER_SIDE}")
    if abs(size / tile - round(size / tile)) > 1e-6:
        check.fail("tile", f"{tile} does not divide the room size {size} into whole tiles")
    name = raw["name"] if "name" in raw else _stem_name(Path(str(source)).stem)
    if not isinstance(name, str):
        check.fail("name", f"expected a string, got {type(name).__name__}")
    if not NAME.fullmatch(name):
        check.fail(
            "name",
            f"{name[:120]!r} is not a world name: letters, digits, '-', '_' and '.', not starting with a dot, "
            f"1-{MAX_NAME} characters (a suite writes each room's files under its name)",
        )
    obstacles = check.sequence(raw["obstacles"], "obstacles", MAX_OBSTACLES)
    obstacles = tuple(check.obstacle(o, f"obstacles[{i}]", size) for i, o in enumerate(obstacles))
    start = check.start(raw["start"], size)
    dirt = tuple(check.point(d, f"dirt[{i}]") for i, d in enumerate(check.sequence(raw["dirt"], "dirt", MAX_DIRT)))
    colors = {key: check.color(raw[key], key) for key in ("wall_color", "floor_color") if key in raw}
    world = World(name, size, tile, start, obstacles, dirt, Path(str(source)), **colors)
    _check_placement(world, check)
    return world


def _stem_name(stem: str) -> str:
    """A world file's stem as a world name (a file may be called anything): other characters as `_`, no leading dot,
    at most `MAX_NAME` characters; `world` when nothing is left."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", stem).lstrip(".")[:MAX_NAME] or "world"


def same_room(a: World, b: World) -> bool:
    """Whether two worlds share the room (size, tiles, obstacles, colours), whatever their dirt."""
    return (a.size, a.tile, a.obstacles, a.wall_color, a.floor_color) == (
        b.size,
        b.tile,
        b.obstacles,
        b.wall_color,
        b.floor_color,
    )


def world_to_dict(world: World) -> dict:
    """A world as the plain mapping of its file (`parse_world` reads it back to an equal world)."""

    def obstacle(o: Obstacle) -> dict:
        raw = {"shape": {Box: "box", Cylinder: "cylinder", Prism: "prism"}[type(o)]}
        raw.update({k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(o).items()})
        return raw

    start = world.start
    return {
        "name": world.name,
        "size": world.size,
        "tile": world.tile,
        "start": {"x": start.x, "y": start.y, "yaw": "random" if start.yaw is None else start.yaw},
        "wall_color": list(world.wall_color),
        "floor_color": list(world.floor_color),
        "obstacles": [obstacle(o) for o in world.obstacles],
        "dirt": [list(d) for d in world.dirt],
    }


def save_world(world: World, path: str | Path) -> Path:
    """Write a world file (YAML), atomically: a temp file beside it, then a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(yaml.safe_dump(world_to_dict(world), sort_keys=False, default_flow_style=None))
    os.replace(tmp, path)
    return path


def _check_placement(world: World, check: "_Checker") -> None:
    """Where things stand relative to each other: inside the room, not inside obstacles, every spot reachable."""
    half = world.size / 2
    x0, y0 = world.start.x, world.start.y
    wall = half - max(abs(x0), abs(y0))
    obstacle = min((geometry.signed_distance(np.array([[x0, y0]]), o)[0] for o in world.obstacles), default=np.inf)
    if wall < ROBOT_RADIUS:
        where = "outside the room" if wall <= 0 else "touching a wall"
        check.fail("start", f"the robot (radius {ROBOT_RADIUS} m) at ({x0}, {y0}) would be {where}")
    if obstacle < ROBOT_RADIUS:
        check.fail(
            "start", f"the robot (radius {ROBOT_RADIUS} m) at ({x0}, {y0}) would be inside an obstacle or touch it"
        )
    seen: dict[tuple[int, int], int] = {}
    spots = np.asarray(world.dirt, dtype=np.float64).reshape(-1, 2)
    inside = np.zeros((len(world.obstacles), len(spots)), dtype=bool)
    for j, o in enumerate(world.obstacles):
        inside[j] = geometry.signed_distance(spots, o) <= 0
    for i, (x, y) in enumerate(world.dirt):
        if abs(x) >= half or abs(y) >= half:
            check.fail(f"dirt[{i}]", f"({x}, {y}) is outside the room (half size {half})")
        if inside[:, i].any():
            check.fail(f"dirt[{i}]", f"({x}, {y}) is inside obstacles[{int(np.argmax(inside[:, i]))}]")
        tile = world.tile_index(x, y)
        if tile in seen:
            check.fail(f"dirt[{i}]", f"({x}, {y}) is on the same tile as dirt[{seen[tile]}]")
        seen[tile] = i
    space = geometry.FreeSpace(world, ROBOT_RADIUS)
    for i, (x, y) in enumerate(world.dirt_centers):
        if not space.can_visit(x, y, VISIT_RADIUS):
            check.fail(
                f"dirt[{i}]",
                f"the robot (radius {ROBOT_RADIUS} m) cannot come within {VISIT_RADIUS} m "
                f"of the spot's tile centre ({x}, {y}) from the start: it is walled in",
            )


class _Checker:
    """Type and range checks that raise `WorldError` with the file and key path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, message: str) -> None:
        raise WorldError(f"{self.source}: {key or '<top level>'}: {message}")

    def mapping(self, value: Any, key: str, required: set[str], optional: set[str]) -> None:
        if not isinstance(value, dict):
            self.fail(key, f"expected a mapping, got {type(value).__name__}")
        prefix = f"{key}." if key else ""
        for name in sorted(required - value.keys()):
            self.fail(prefix + name, "missing required key")
        for name in sorted(value.keys() - required - optional, key=str):
            self.fail(prefix + str(name), "unknown key")

    def sequence(self, value: Any, key: str, most: int) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            self.fail(key, f"expected a list, got {type(value).__name__}")
        if len(value) > most:
            self.fail(key, f"{len(value)} entries; at most {most}")
        return value

    def number(self, value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f"expected a finite number, got {value!r}")
        return float(value)

    def positive(self, value: Any, key: str) -> float:
        number = self.number(value, key)
        if number <= 0:
            self.fail(key, f"must be positive, got {number}")
        return number

    def point(self, value: Any, key: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            self.fail(key, f"expected [x, y], got {value!r}")
        return self.number(value[0], f"{key}[0]"), self.number(value[1], f"{key}[1]")

    def color(self, value: Any, key: str) -> tuple[float, float, float]:
        if not isinstance(value, list) or len(value) != 3:
            self.fail(key, f"expected [r, g, b], got {value!r}")
        rgb = tuple(self.number(c, f"{key}[{i}]") for i, c in enumerate(value))
        if not all(0.0 <= c <= 1.0 for c in rgb):
            self.fail(key, f"colour components must lie in 0..1, got {list(rgb)}")
        return rgb

    def start(self, value: Any, size: float) -> Start:
        self.mapping(value, "start", {"x", "y", "yaw"}, set())
        yaw = value["yaw"]
        if yaw != "random":
            yaw = self.number(yaw, "start.yaw")
        else:
            yaw = None
        return Start(self.number(value["x"], "start.x"), self.number(value["y"], "start.y"), yaw)

    def obstacle(self, value: Any, key: str, room: float) -> Obstacle:
        if not isinstance(value, dict):
            self.fail(key, f"expected a mapping, got {type(value).__name__}")
        shape = value.get("shape")
        if shape not in _OBSTACLE_KEYS:
            self.fail(f"{key}.shape", f"unknown shape {shape!r} (known: {', '.join(_OBSTACLE_KEYS)})")
        self.mapping(value, key, *_OBSTACLE_KEYS[shape])
        common = dict(x=self.number(value["x"], f"{key}.x"), y=self.number(value["y"], f"{key}.y"))
        if "height" in value:
            common["height"] = self.positive(value["height"], f"{key}.height")
        if "color" in value:
            common["color"] = self.color(value["color"], f"{key}.color")
        if shape != "cylinder" and "yaw" in value:
            common["yaw"] = self.number(value["yaw"], f"{key}.yaw")
        if shape == "box":
            size = value["size"]
            if not isinstance(size, list) or len(size) != 2:
                self.fail(f"{key}.size", f"expected [length, width], got {size!r}")
            common["size"] = tuple(self.positive(s, f"{key}.size[{i}]") for i, s in enumerate(size))
            obstacle: Obstacle = Box(**common)
        elif shape == "cylinder":
            obstacle = Cylinder(radius=self.positive(value["radius"], f"{key}.radius"), **common)
        else:
            obstacle = Prism(side=self.positive(value["side"], f"{key}.side"), **common)
        if geometry.extent(obstacle) > room / 2:
            self.fail(key, f"the {shape} at ({obstacle.x}, {obstacle.y}) reaches outside the room")
        return obstacle
