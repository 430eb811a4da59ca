"""Dirt layouts for training (paper Section IV-D): the static layout, or new random ones on a schedule."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from envs.apartments import ApartmentSpec, generate_apartment
from envs.geometry import FreeSpace
from envs.procedural import RoomSpec, generate_room
from envs.world import ROBOT_RADIUS, VISIT_RADIUS, World

TRAINING_ROOM_SEEDS = 1_000_000
"""`layout=procedural` (and `apartments`, `mixed`) trains in the rooms and apartments of seeds 0 .. 999,999; the
unseen-room suite's seeds lie above, the apartments suite's from 2,000,000."""
KINDS = ("static", "random", "procedural", "apartments", "mixed")
FAMILIES = {"procedural": generate_room, "apartments": generate_apartment}
"""The generated room families, by the name a layout's state gives them."""
SIZES = {"procedural": RoomSpec().size, "apartments": ApartmentSpec().size}
"""Each family's smallest and largest room side in metres."""


def free_dirt_tiles(world: World) -> list[tuple[int, int]]:
    """Tiles whose centre the robot can reach and that are not visited at the start already."""
    space = FreeSpace(world, ROBOT_RADIUS)
    tiles = []
    for col in range(world.tiles_per_side):
        for row in range(world.tiles_per_side):
            x, y = world.tile_center(col, row)
            if np.hypot(x - world.start.x, y - world.start.y) >= VISIT_RADIUS and space.can_reach(x, y):
                tiles.append((col, row))
    return tiles


def random_dirt_layout(
    world: World, rng: np.random.Generator, n_min: int = 15, n_max: int = 25, tiles: list[tuple[int, int]] | None = None
) -> World:
    """The same room and obstacles with `n_min`..`n_max` dirt spots on free, reachable tiles."""
    tiles = free_dirt_tiles(world) if tiles is None else tiles
    if not 0 < n_min <= n_max:
        raise ValueError(f"layout dirt counts: need 0 < n_min <= n_max, got {n_min}, {n_max}")
    if n_max > len(tiles):
        raise ValueError(f"world {world.name!r}: only {len(tiles)} free tiles for up to {n_max} dirt spots")
    count = int(rng.integers(n_min, n_max + 1))
    chosen = rng.choice(len(tiles), size=count, replace=False)
    return world.with_dirt([world.tile_center(*tiles[i]) for i in sorted(chosen)])


@dataclasses.dataclass
class LayoutSchedule:
    """Which dirt layout (or room) each training episode uses.

    `static`: the world's own layout always. `random`: the world's layout for the first
    `warmup` episodes, then a new random layout every `every` episodes (the paper: 100 and 5).
    `procedural`: the world for the first `warmup` episodes, then a new procedural room
    (`envs.procedural`, a seed below `TRAINING_ROOM_SEEDS`) every `every` episodes, its own dirt included.
    `apartments`: the same with apartments (`envs.apartments`); `mixed`: each new room a procedural room or an
    apartment, even odds. `curriculum` > 0: over that many episodes after the warm-up, a generated room's side may
    grow from its family's smallest to its largest (`SIZES`, linearly; a seed drawn with a larger room is passed
    over for the next); 0: every size from the start.
    """

    kind: str = "static"
    warmup: int = 100
    every: int = 5
    n_min: int = 15
    n_max: int = 25
    curriculum: int = 0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"layout.kind: expected one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.warmup < 0 or self.every < 1 or self.curriculum < 0:
            raise ValueError(
                f"layout: need warmup >= 0, every >= 1 and curriculum >= 0, got {self.warmup}, {self.every}, "
                f"{self.curriculum}"
            )
        self._tiles: dict[str, list[tuple[int, int]]] = {}
        self._current: World | None = None
        self._room: int | None = None
        self._family = "procedural"

    def shared_by(self, workers: int) -> LayoutSchedule:
        """The schedule of each of `workers` envs that train side by side. Each counts only its own episodes, so
        each keeps the world's layout for ceil(warmup / workers) of them: together they run about `warmup`
        episodes in it first, as one env does (the paper: the run's first 100), and then each layout lasts `every`
        episodes of one worker (a curriculum is shared out the same way). A count shared across processes would be
        exact but order-dependent; this one keeps a seed's run reproducible."""
        if workers < 1:
            raise ValueError(f"layout: need workers >= 1 to share the schedule, got {workers}")
        shared = {"warmup": math.ceil(self.warmup / workers), "curriculum": math.ceil(self.curriculum / workers)}
        return dataclasses.replace(self, **shared)

    def layout(self, base: World, episode: int, rng: np.random.Generator) -> World:
        """The world for episode number `episode` (0-based)."""
        if self.kind == "static" or episode < self.warmup:
            return base
        if self._current is None or (episode - self.warmup) % self.every == 0:
            if self.kind in ("procedural", "apartments", "mixed"):
                family = self.kind if self.kind != "mixed" else ("procedural", "apartments")[int(rng.integers(2))]
                largest = self.largest(family, episode)
                while True:
                    self._family, self._room = family, int(rng.integers(TRAINING_ROOM_SEEDS))
                    self._current = FAMILIES[family](self._room)
                    if self._current.size <= largest + 1e-9:
                        return self._current
            if base.name not in self._tiles:
                self._tiles[base.name] = free_dirt_tiles(base)
            self._current = random_dirt_layout(base, rng, self.n_min, self.n_max, self._tiles[base.name])
        return self._current

    def largest(self, family: str, episode: int) -> float:
        """The largest room side (m) a new room of `family` may have at episode `episode` (0-based)."""
        low, high = SIZES[family]
        if not self.curriculum:
            return high
        return low + (high - low) * min(1.0, max(0, episode - self.warmup) / self.curriculum)

    def state(self) -> list[list[float]] | int | dict | None:
        """The layout now in use as plain data for a checkpoint: a random layout's dirt spots, a procedural
        room's seed, an apartment's (`{"family": "apartments", "seed": n}`), or None."""
        if self._current is None:
            return None
        if self._room is None:
            return [list(spot) for spot in self._current.dirt]
        return self._room if self._family == "procedural" else {"family": self._family, "seed": self._room}

    def load_state(self, base: World, state: list[list[float]] | int | dict | None) -> None:
        """Use again the layout `state()` described (a random one in the room of `base`)."""
        if state is None:
            self._current = None
        elif isinstance(state, int):
            self._family, self._room, self._current = "procedural", state, generate_room(state)
        elif isinstance(state, dict):
            self._family, self._room = state["family"], int(state["seed"])
            self._current = FAMILIES[self._family](self._room)
        else:
            self._current = base.with_dirt([tuple(spot) for spot in state])
