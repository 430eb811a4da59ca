"""Driving the base: the few motion rules every scripted action source shares (pure pursuit along a path, the slow
hard turn), over the 7 actions of `envs.robot`."""

from __future__ import annotations

import math

import numpy as np

from envs.robot import ACTIONS, FAST, SLOW, STRAIGHT, TURNS


def same(a: float, b: float) -> bool:
    """Speeds arrive as float32: compare them with a tolerance."""
    return abs(a - b) < 1e-5


def straight_on(w: float) -> int:
    """The action towards driving straight at full speed from turn rate `w`: STRAIGHT while turning, then FAST."""
    return FAST if same(w, 0.0) else STRAIGHT


def wrap_angle(a: float) -> float:
    """An angle wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def pursue(v: float, w: float, error: float) -> int:
    """Pure pursuit's action for a heading `error` (rad) to the carrot: slow down for a sharp turn, then set the
    turn rate nearest 2 x error, then the speed."""
    want_w = min(TURNS, key=lambda a: abs(ACTIONS[a] - 2.0 * error))
    want_v = FAST if abs(error) < 0.3 else SLOW
    if want_v == SLOW and not same(v, ACTIONS[SLOW]):
        return SLOW
    if not same(ACTIONS[want_w], w):
        return want_w
    if not same(ACTIONS[want_v], v):
        return want_v
    return want_w


def hard_turn(v: float, w: float, action: int) -> int:
    """The next action of a slow hard turn `action` (LEFT or RIGHT) at (v, w): the turn rate, then the slow speed."""
    if not same(w, ACTIONS[action]):
        return action
    return action if same(v, ACTIONS[SLOW]) else SLOW


def carrot(path: np.ndarray, xy: np.ndarray, lookahead: float, start: int = 0) -> tuple[int, np.ndarray]:
    """Pure pursuit's carrot on a (K, 2) `path` from `start` on: (the index of the waypoint nearest `xy`, the first
    waypoint after it at least `lookahead` m from `xy`, else the path's end)."""
    ahead = np.hypot(*(path[start:] - xy).T)
    near = int(ahead.argmin())
    beyond = np.flatnonzero(ahead[near:] >= lookahead)
    return start + near, path[start + near + int(beyond[0])] if len(beyond) else path[-1]


def follow(
    path: np.ndarray, pose: np.ndarray, v: float, w: float, lookahead: float, start: int = 0
) -> tuple[int, int, float]:
    """One step of pure pursuit along `path` from `pose` (x, y, yaw) at (v, w): (the nearest waypoint's index, the
    action, the carrot's heading in rad)."""
    index, point = carrot(path, pose[:2], lookahead, start)
    heading = math.atan2(point[1] - pose[1], point[0] - pose[0])
    return index, pursue(v, w, wrap_angle(heading - pose[2])), heading
