"""Rewards. `DirtReward` is the paper's Eq. 5-10; a new reward is one class in `REWARDS`."""

from __future__ import annotations

import dataclasses
import math


def drive_reward(v: float, w: float) -> float:
    """Eq. 5 (Xie et al.): r_drive = v cos(w) 0.2 - 0.01, v in m/s, w in rad/s."""
    return v * math.cos(w) * 0.2 - 0.01


@dataclasses.dataclass(frozen=True)
class DirtReward:
    """The CleanNav reward, Eq. 5-10, with the paper's k_c, k_f, k_a (defaults 2, +1, -1).

    With d the distance from the robot's centre to the closest unvisited dirt spot and
    m = d_{t-1} - d_t (Eq. 7):

    - bump (Eq. 6): `collision` (-10), whatever else happened;
    - a spot visited on this step (scenario 2, Eq. 9): r_drive + k_f per spot visited. This is the
      step on which the closest spot changes, so m would compare distances to two different spots;
      we do not compute it there. The paper's own reading: "it is good to drive over dirt (+1)";
    - m > 0 (scenario 1, Eq. 8): r_drive * k_c;
    - m < 0 (scenario 3, Eq. 10): r_drive * k_a. Scenario 2's "m < 0 and d_t < 0.5" cannot occur
      otherwise, since a spot closer than 0.5 m is visited and removed;
    - m == 0 (left open by the paper: no approach and no retreat): plain r_drive;
    - no dirt left before the step (cannot happen inside an episode, which then ends): r_drive.
    """

    k_c: float = 2.0
    k_f: float = 1.0
    k_a: float = -1.0
    collision: float = -10.0

    def __call__(self, v: float, w: float, d_prev: float, d_now: float, visited: int, bumped: bool) -> float:
        if bumped:
            return self.collision
        r = drive_reward(v, w)
        if visited > 0:
            return r + self.k_f * visited
        if math.isinf(d_prev):
            return r
        m = d_prev - d_now
        if m > 0:
            return r * self.k_c
        if m < 0:
            return r * self.k_a
        return r


@dataclasses.dataclass(frozen=True)
class DriveReward:
    """Xie et al.'s obstacle-avoidance reward alone: Eq. 5 and the collision penalty, no dirt terms."""

    collision: float = -10.0

    def __call__(self, v: float, w: float, d_prev: float, d_now: float, visited: int, bumped: bool) -> float:
        return self.collision if bumped else drive_reward(v, w)


REWARDS = {"paper": DirtReward, "drive": DriveReward}


def make_reward(name: str = "paper", **params: float) -> DirtReward | DriveReward:
    """Build a reward by its config name; unknown names and parameters are clear errors."""
    if name not in REWARDS:
        raise ValueError(f"reward.name: unknown reward {name!r} (known: {', '.join(REWARDS)})")
    cls = REWARDS[name]
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ValueError(f"reward.{unknown[0]}: not a parameter of reward {name!r} (known: {', '.join(sorted(known))})")
    return cls(**{k: float(v) for k, v in params.items()})
