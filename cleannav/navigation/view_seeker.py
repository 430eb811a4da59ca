"""`ViewSeeker`: a scripted teacher whose every choice is a function of what the navigator's Q-network reads, its
`map` view, its `bumper` (this step's contact) and its `motion` (the wheel command in force), so that all it decides
by is in the network's inputs. The explorer teacher (`seeker_explore`) also decides by its own map beyond the view's
12.8 m, its held path and its counters, which no view shows.

It drives pure pursuit to where the shortest path, over the view's seen floor clear of its obstacles, crosses a ring
`CARROT_PIXELS` about the robot: the path to the nearest remembered spot; with none it can reach, to the nearest
frontier; with neither, to the nearest seen floor its body has not covered (FCRNO2, or the camera's reach, may have
missed a spot there). Pressed on an obstacle it turns hard, keeping a hard turn already in force, until it is free.
The map view is built from the robot's own perception and odometry (`cleannav.navigation.map_view`); the teacher
reads nothing else of the simulator, and it is a training aid only, as every teacher is.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from tensordict import TensorDictBase

from cleannav.navigation.map_view import LAYERS
from cleannav.navigation.motion import pursue, same, straight_on
from envs.robot import ACTIONS, LEFT, RIGHT
from modules.d3qn import MAP_CELLS

CARROT_PIXELS = 3
"""The carrot's distance from the robot's pixels, in view pixels (0.6 m at 0.2 m a pixel): pure pursuit's
lookahead."""
CLEARANCE_PIXELS = 2
"""How far a path keeps from the view's obstacle pixels where it can (0.4 m: the robot's 0.18 m radius, a pixel's
half and a margin); then a pixel, then none (a robot pressed on a wall stands within its clearance)."""
SPOT_PIXELS = 2
"""A remembered spot's reach (0.4 m) spans 2 pixels about its centre."""
_CENTRE = (MAP_CELLS - 1) / 2
"""Where the robot stands in view pixels (row and column): between the four centre pixels."""
_MIDDLE = slice(MAP_CELLS // 2 - 1, MAP_CELLS // 2 + 1)
"""The four centre pixels' rows (and columns), under the robot."""


def _layer(view: np.ndarray, name: str) -> np.ndarray:
    return view[LAYERS.index(name)] > 0


def _grow(mask: np.ndarray, r: int = 1) -> np.ndarray:
    """`mask` grown by a (2 r + 1)-cell square (OpenCV's dilation: beyond the edge counts as empty)."""
    kernel = np.ones((2 * r + 1, 2 * r + 1), np.uint8)
    return cv2.dilate(mask.view(np.uint8), kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0).view(bool)


def spot_cores(dirt: np.ndarray) -> np.ndarray:
    """The middle of each remembered spot's reach: the cells of `dirt` whose (2 `SPOT_PIXELS` + 1)-pixel square is
    all dirt, and any dirt cell beyond such a square (a spot cut by the view's edge): steering at the reach's edge
    leaves the robot beside a spot it never cleans."""
    inner = ~_grow(~dirt, SPOT_PIXELS)
    return inner | (dirt & ~_grow(inner, SPOT_PIXELS))


def wavefront(free: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """Breadth-first 8-connected distances in cells over `free` from the cells of `sources` (-1: not reached)."""
    dist = np.where(sources, 0, -1).astype(np.int32)
    front, k = sources.copy(), 0
    while front.any():
        k += 1
        front = _grow(front) & free & (dist < 0)
        dist[front] = k
    return dist


def carrot_bearing(view: np.ndarray, carrot: int = CARROT_PIXELS) -> float | None:
    """The bearing (rad, left positive) from the robot to where a shortest path to its nearest goal (a spot's core,
    else a frontier, else uncovered floor: `ViewSeeker`) crosses the square ring `carrot` pixels about it (the mean
    of the ring's cells on a shortest way), over floor `CLEARANCE_PIXELS` clear of the view's obstacles where it
    can be (a goal cell itself may lie within it: dirt lies along walls); None where it reaches none or stands on
    one. `view`: (5, n, n), row 0 ahead, column 0 to the left."""
    obstacle, floor = _layer(view, "obstacle"), _layer(view, "floor")
    clear = floor & ~_grow(obstacle, CLEARANCE_PIXELS)
    goals = (
        spot_cores(_layer(view, "dirt")),
        _layer(view, "frontier"),
        clear & ~_grow(_layer(view, "trail")),
    )
    start = np.zeros_like(obstacle)
    start[_MIDDLE, _MIDDLE] = True
    for free in (clear, floor & ~_grow(obstacle), floor & ~obstacle):  # less, where the robot stands within it
        free = free | start | goals[0] | goals[1]
        reach = wavefront(free, start)
        reached = reach >= 0
        goal = next((g & reached for g in goals if (g & reached).any()), None)
        if goal is not None:
            break
    if goal is None or (goal & start).any():
        return None
    to_goal = wavefront(free, goal)
    ring = _grow(start, carrot) & ~_grow(start, carrot - 1) & (to_goal >= 0) & reached
    if not ring.any():
        return None
    way = reach + to_goal  # the length of the shortest way to the goal through each cell
    rows, cols = np.nonzero(ring & (way == way[ring].min()))
    return math.atan2(_CENTRE - cols.mean(), _CENTRE - rows.mean())


class ViewSeeker:
    """The teacher `view_seeker` (module docstring): an `ActionSource` that always acts, reading `map_stack`,
    `contact` and `velocity` of a step."""

    def __call__(self, td: TensorDictBase) -> int:
        v, w = (float(x) for x in td["velocity"])
        pressed = bool(td["contact"])
        if pressed and same(abs(w), ACTIONS[LEFT]):
            return LEFT if w > 0 else RIGHT
        bearing = carrot_bearing(td["map_stack"].numpy())
        if pressed:
            return LEFT if bearing is None or bearing > 0 else RIGHT
        return straight_on(w) if bearing is None else pursue(v, w, bearing)
