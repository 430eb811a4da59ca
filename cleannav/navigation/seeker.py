"""`DirtSeeker`: a scripted camera policy on the robot's own dirt view, the yardstick a learned robot must beat. When at
least `min_pixels` dirt pixels show in the newest dirt frame, it pure-pursues their mean column; otherwise it drives
straight at full speed. An `ActionSource` (`cleannav.navigation.contract`) that always acts."""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from cleannav.navigation.motion import pursue, straight_on
from envs.scene import CAMERA_HFOV

DIRT_BYTE = 127
"""A dirt-view pixel shows dirt above this byte (p > 0.5 on the 0..255 scale), as the robot's own map reads it."""


def column_bearing(column: float, width: int) -> float:
    """The bearing (rad, left positive, as yaw turns) of image column `column` (0 at the left edge, pixel centres at
    k + 0.5) in an image `width` columns wide across the camera's `CAMERA_HFOV` degrees, through the pinhole."""
    x = (column - width / 2) / (width / 2) * math.tan(math.radians(CAMERA_HFOV / 2))
    return -math.atan(x)


class DirtSeeker:
    """Steers at the dirt it sees: the mean column of the newest dirt frame's dirt pixels, once at least
    `min_pixels` of them show, is the carrot's bearing for pure pursuit (`cleannav.navigation.motion.pursue`); with
    fewer, bump_turn's straight walk at full speed."""

    def __init__(self, min_pixels: int = 10) -> None:
        self.min_pixels = min_pixels

    def __call__(self, td: TensorDictBase) -> int:
        v, w = (float(x) for x in td["velocity"])
        dirt = td["dirt"].reshape(-1, td["dirt"].shape[-1]) > DIRT_BYTE  # (rows, W) of the newest frame
        columns = torch.nonzero(dirt)[:, 1]
        if len(columns) >= self.min_pixels:
            return pursue(v, w, column_bearing(float(columns.double().mean()) + 0.5, dirt.shape[-1]))
        return straight_on(w)
