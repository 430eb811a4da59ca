"""The robot's 7 discrete actions and its exact unicycle motion (Xie et al. 2017, D3QN)."""

from __future__ import annotations

import math

import numpy as np

DT = 0.2
"""Control step in seconds (5 Hz)."""

ACTIONS = (0.4, 0.2, math.pi / 6, math.pi / 12, 0.0, -math.pi / 12, -math.pi / 6)
"""Actions 0-1 set the linear speed v (m/s) and keep w; actions 2-6 set w (rad/s) and keep v."""

FAST, SLOW, LEFT, HALF_LEFT, STRAIGHT, HALF_RIGHT, RIGHT = range(7)
"""The actions by name: v = 0.4 or 0.2 m/s; w = +pi/6, +pi/12, 0, -pi/12, -pi/6 rad/s."""
TURNS = (LEFT, HALF_LEFT, STRAIGHT, HALF_RIGHT, RIGHT)
"""The actions that set w."""
N_ACTIONS = len(ACTIONS)
INITIAL_VELOCITY = (0.4, 0.0)


def apply_action(action: int, v: float, w: float) -> tuple[float, float]:
    """The (v, w) command after `action`; the other component persists."""
    if not 0 <= action < N_ACTIONS:
        raise ValueError(f"action: expected 0..{N_ACTIONS - 1}, got {action}")
    return (ACTIONS[action], w) if action < 2 else (v, ACTIONS[action])


def integrate(pose: np.ndarray, v: float, w: float, dt: float = DT) -> np.ndarray:
    """Exact pose (x, y, yaw) after driving (v, w) for dt seconds."""
    x, y, yaw = pose
    if abs(w) < 1e-12:
        return np.array([x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw])
    new_yaw = yaw + w * dt
    return np.array(
        [
            x + v / w * (math.sin(new_yaw) - math.sin(yaw)),
            y - v / w * (math.cos(new_yaw) - math.cos(yaw)),
            math.atan2(math.sin(new_yaw), math.cos(new_yaw)),
        ]
    )
