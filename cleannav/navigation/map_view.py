"""The `map` view: the robot's memory as a picture its Q-network reads. A heading-up crop of its own floor map
(`OwnMap`, kept from its own perception, bumper, dirt intake and odometry by `MapMemory`) around it, one channel a
layer: obstacles, seen floor, remembered dirt it has not visited, its trail, and frontiers (floor it may reach next
to floor it has not looked at). Built by a TorchRL transform, one map per env of the batch, anew at each reset.

Hand-written: the crop samples a few thousand cells of the robot's own grid along its heading (a gather in NumPy);
no TorchRL transform keeps a map.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import Transform

from cleannav.navigation.own_map import MapMemory, OwnMap
from modules.d3qn import MAP_CELLS, MAP_LAYERS, VIEWS

MAP_CELL_M = 0.2
"""Metres a map view pixel spans: 2 x 2 cells of the own map, a pixel set where any of them holds its layer (a
wall 0.1 m thick still shows)."""
LAYERS = ("obstacle", "floor", "dirt", "trail", "frontier")
"""The map view's channels in order (`modules.d3qn.MAP_LAYERS` of them)."""
EXPLORED_KEY = "explored_m2"
"""The floor area, in m², that the robot's own map counts as explored (`OwnMap.explored`), written beside the map
view for `CoverageReward`."""


def layers(own: OwnMap) -> np.ndarray:
    """(n, n) uint8, bit k set where layer k of `LAYERS` holds: the own map's obstacle cells, seen floor, cells
    within reach of a remembered spot, the cells its body covered, and its frontier cells."""
    packed = np.zeros((own.n, own.n), np.uint8)
    if own.origin is None or not (own.floor | own.obstacle).any():
        return packed
    box = own.box()  # outside it the map holds nothing but the trail, which lies inside it
    grids = (own.blocked(box), own.floor[box] > 0, own.spots(box), own.trail[box], own.frontier(box))
    for bit, grid in enumerate(grids):
        packed[box] |= grid.astype(np.uint8) << bit
    return packed


def egocentric(own: OwnMap, pose: np.ndarray, cells: int = MAP_CELLS, cell_m: float = MAP_CELL_M) -> np.ndarray:
    """(5, cells, cells) uint8, 255 where a layer holds: row 0 lies farthest ahead of the robot and column 0
    farthest to its left, the robot at the centre; a pixel samples the own map at 4 points a quarter pixel from its
    centre (what lies outside the map is empty)."""
    x, y, yaw = (float(v) for v in pose)
    centre = (cells / 2 - np.arange(cells) - 0.5) * cell_m
    offsets = (centre[:, None] + np.array([-cell_m / 4, cell_m / 4])[None, :]).reshape(-1)  # 2 sub-points a pixel
    a, b = np.meshgrid(offsets, offsets, indexing="ij")  # metres ahead, metres to the left
    sampled = np.zeros((2 * cells, 2 * cells), np.uint8)
    if own.origin is not None:
        wx = x + a * math.cos(yaw) - b * math.sin(yaw)
        wy = y + a * math.sin(yaw) + b * math.cos(yaw)
        rows = np.floor((wy - own.origin[1]) / own.res).astype(np.int64)
        cols = np.floor((wx - own.origin[0]) / own.res).astype(np.int64)
        inside = (rows >= 0) & (rows < own.n) & (cols >= 0) & (cols < own.n)
        sampled[inside] = layers(own)[rows[inside], cols[inside]]
    pooled = np.bitwise_or.reduce(sampled.reshape(cells, 2, cells, 2), axis=(1, 3))
    bits = (pooled[None] >> np.arange(len(LAYERS), dtype=np.uint8)[:, None, None]) & 1
    return bits * np.uint8(255)


class OwnMapView(Transform):
    """Writes `map_stack` (5, 64, 64) uint8, the map view, from each step's pose, newest depth and dirt frames
    (after `ToBytes` and the crop), bumper and dirt intake (`MapMemory`), and `explored_m2` (1,), the floor its map
    counts as explored; the maps of a batch of envs apart, each started anew when its env resets. `camera`: the
    (H, W) the depth frames' rays are taken over."""

    def __init__(self, camera: tuple[int, int]) -> None:
        super().__init__(
            in_keys=["pose", "depth", "contact_steps", "dirt_left"], out_keys=[VIEWS["map"].key, EXPLORED_KEY]
        )
        self.camera = tuple(camera)
        self.memories: list[MapMemory | None] = []

    def _write(self, td: TensorDictBase, observe: torch.Tensor) -> TensorDictBase:
        """Each env's map view and explored area into `td`, its memory first told the step of each env `observe`
        marks."""
        flat = td.reshape(-1)
        views, explored = [], []
        for i, memory in enumerate(self.memories):
            if bool(observe[i]):
                memory.observe(flat[i])
            views.append(torch.from_numpy(egocentric(memory.map, memory.pose)))
            explored.append(float(memory.map.explored.sum()) * memory.map.res**2)
        td.set(self.out_keys[0], torch.stack(views).reshape(*td.shape, MAP_LAYERS, MAP_CELLS, MAP_CELLS))
        return td.set(self.out_keys[1], torch.tensor(explored, dtype=torch.float32).reshape(*td.shape, 1))

    def _call(self, td: TensorDictBase) -> TensorDictBase:
        return self._write(td, torch.ones(td.numel(), dtype=torch.bool))

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        """A reset starts the map of each env it resets (`_reset`, where the batch resets part of its envs; all of
        them without it) anew from the reset's observation; the others keep theirs."""
        n, mask = td_reset.numel(), td.get("_reset", None)
        fresh = torch.ones(n, dtype=torch.bool) if mask is None else mask.reshape(-1).cpu()
        if len(self.memories) != n:  # the first reset, or another batch: every env starts over
            self.memories, fresh = [None] * n, torch.ones(n, dtype=torch.bool)
        for i in fresh.nonzero().reshape(-1).tolist():
            self.memories[i] = MapMemory(self.camera)
        return self._write(td_reset, fresh)

    def transform_observation_spec(self, spec: Composite) -> Composite:
        shape = (*spec.shape, MAP_LAYERS, MAP_CELLS, MAP_CELLS)
        spec[self.out_keys[0]] = Bounded(0, 255, shape, dtype=torch.uint8, device=spec.device)
        spec[self.out_keys[1]] = Unbounded((*spec.shape, 1), dtype=torch.float32, device=spec.device)
        return spec


class CoverageReward(Transform):
    """Adds `k_e` per m² of floor the robot's own map newly explores on the step to its reward: the coverage reward
    of Active Neural SLAM's exploration policy (Chaplot et al. 2020), read from the robot's own map (its
    `explored_m2` before and after the step), so that driving on into floor it has not seen pays and circling over
    seen floor does not. Training only; it follows `OwnMapView` in the chain."""

    def __init__(self, k_e: float) -> None:
        super().__init__(in_keys=[EXPLORED_KEY], out_keys=["reward"])
        self.k_e = float(k_e)

    def _step(self, td: TensorDictBase, next_td: TensorDictBase) -> TensorDictBase:
        reward = next_td.get("reward")
        gain = (next_td.get(EXPLORED_KEY) - td.get(EXPLORED_KEY)).reshape(reward.shape)
        return next_td.set("reward", reward + self.k_e * gain.to(reward.dtype))

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        return td_reset
