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
from torchrl.data import Bounded, Composite
from torchrl.envs import Transform

from cleannav.navigation.own_map import MapMemory, OwnMap
from modules.d3qn import MAP_CELLS, MAP_LAYERS, VIEWS

MAP_CELL_M = 0.2
"""Metres a map view pixel spans: 2 x 2 cells of the own map, a pixel set where any of them holds its layer (a
wall 0.1 m thick still shows)."""
LAYERS = ("obstacle", "floor", "dirt", "trail", "frontier")
"""The map view's channels in order (`modules.d3qn.MAP_LAYERS` of them)."""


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
    (after `ToBytes` and the crop), bumper and dirt intake (`MapMemory`); the maps of a batch of envs apart, each
    started anew when its env resets. `camera`: the (H, W) the depth frames' rays are taken over."""

    def __init__(self, camera: tuple[int, int]) -> None:
        super().__init__(in_keys=["pose", "depth", "contact_steps", "dirt_left"], out_keys=[VIEWS["map"].key])
        self.camera = tuple(camera)
        self.memories: list[MapMemory | None] = []

    def _views(self, td: TensorDictBase, observe: torch.Tensor) -> torch.Tensor:
        """Each env's map view, its memory first told the step of each env `observe` marks."""
        flat = td.reshape(-1)
        views = []
        for i, memory in enumerate(self.memories):
            if bool(observe[i]):
                memory.observe(flat[i])
            views.append(torch.from_numpy(egocentric(memory.map, memory.pose)))
        return torch.stack(views).reshape(*td.shape, MAP_LAYERS, MAP_CELLS, MAP_CELLS)

    def _call(self, td: TensorDictBase) -> TensorDictBase:
        return td.set(self.out_keys[0], self._views(td, torch.ones(td.numel(), dtype=torch.bool)))

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        """A reset starts the map of each env it resets (`_reset`, where the batch resets part of its envs; all of
        them without it) anew from the reset's observation; the others keep theirs."""
        n, mask = td_reset.numel(), td.get("_reset", None)
        fresh = torch.ones(n, dtype=torch.bool) if mask is None else mask.reshape(-1).cpu()
        if len(self.memories) != n:  # the first reset, or another batch: every env starts over
            self.memories, fresh = [None] * n, torch.ones(n, dtype=torch.bool)
        for i in fresh.nonzero().reshape(-1).tolist():
            self.memories[i] = MapMemory(self.camera)
        return td_reset.set(self.out_keys[0], self._views(td_reset, fresh))

    def transform_observation_spec(self, spec: Composite) -> Composite:
        shape = (*spec.shape, MAP_LAYERS, MAP_CELLS, MAP_CELLS)
        spec[self.out_keys[0]] = Bounded(0, 255, shape, dtype=torch.uint8, device=spec.device)
        return spec
