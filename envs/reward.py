"""Rewards. Each reads one `StepRecord` of the env's step; `DirtReward` is the paper's Eq. 5-10. A new reward is one
frozen dataclass in `REWARDS` (its fields are its parameters, a field's `range` metadata their allowed range, which
the training recipe's schema reads) and one YAML in `recipes/config/reward/`."""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class StepRecord:
    """One env step as a reward sees it: the robot's pose before and after, the (v, w) command in force during the
    step, the distance from its centre to the closest unvisited dirt spot before and after (inf: none left), the
    spots visited on the step, whether its motion touched an obstacle (`contact`) and whether the stuck rule ended
    the episode on it (`stuck`: near one point for its steps, no dirt visited; `envs.stuck.StuckRule`)."""

    pose_before: np.ndarray
    pose: np.ndarray
    v: float
    w: float
    d_prev: float
    d_now: float
    visited: int = 0
    contact: bool = False
    stuck: bool = False


def drive_reward(v: float, w: float) -> float:
    """Eq. 5 (Xie et al.): r_drive = v cos(w) 0.2 - 0.01, v in m/s, w in rad/s."""
    return v * math.cos(w) * 0.2 - 0.01


def _param(default: float, **range_: float) -> float:
    """A reward parameter with its default and its allowed range (`low`, `high`), read by the recipe's schema."""
    return dataclasses.field(default=default, metadata={"range": range_} if range_ else {})


@dataclasses.dataclass(frozen=True)
class DirtReward:
    """The CleanNav reward, Eq. 5-10, with the paper's k_c, k_f, k_a (defaults 2, +1, -1).

    With d the distance from the robot's centre to the closest unvisited dirt spot and
    m = d_{t-1} - d_t (Eq. 7):

    - bump (Eq. 6): `collision` (-10), whatever else happened; a step the stuck rule ends gets the same (the paper
      has no stuck rule: a robot circling on the spot is then learned to be as bad as a bump);
    - a spot visited on this step (scenario 2, Eq. 9): r_drive + k_f per spot visited. This is the
      step on which the closest spot changes, so m would compare distances to two different spots;
      we do not compute it there. The paper's own reading: "it is good to drive over dirt (+1)";
    - m > 0 (scenario 1, Eq. 8): r_drive * k_c;
    - m < 0 (scenario 3, Eq. 10): r_drive * k_a. Scenario 2's "m < 0 and d_t < 0.5" cannot occur
      otherwise, since a spot closer than 0.5 m is visited and removed;
    - m == 0 (left open by the paper: no approach and no retreat): plain r_drive;
    - no dirt left before the step (cannot happen inside an episode, which then ends): r_drive.
    """

    k_c: float = _param(2.0, low=0)
    k_f: float = _param(1.0)
    k_a: float = _param(-1.0)
    collision: float = _param(-10.0, high=0)

    def __call__(self, step: StepRecord) -> float:
        if step.contact or step.stuck:
            return self.collision
        r = drive_reward(step.v, step.w)
        if step.visited > 0:
            return r + self.k_f * step.visited
        if math.isinf(step.d_prev):
            return r
        m = step.d_prev - step.d_now
        if m > 0:
            return r * self.k_c
        if m < 0:
            return r * self.k_a
        return r


@dataclasses.dataclass(frozen=True)
class DriveReward:
    """Xie et al.'s obstacle-avoidance reward alone: Eq. 5 and the collision penalty (a stuck step's too), no dirt
    terms."""

    collision: float = _param(-10.0, high=0)

    def __call__(self, step: StepRecord) -> float:
        return self.collision if step.contact or step.stuck else drive_reward(step.v, step.w)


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
