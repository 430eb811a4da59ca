"""The stuck rule: a robot that stays near one point without visiting dirt is stuck (frozen or circling).

One definition for the evaluation protocol (a run ends as `stuck`) and for training (`CleaningEnv`'s
`stuck`: the episode ends with the collision penalty, so circling on the spot is learned to be as bad as a bump).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StuckRule:
    """Stuck once the robot has stayed within `distance` m of one point (the mean of its last `steps`
    positions) and visited no dirt for `steps` steps (`steps=0`: never), so a frozen robot, or one circling
    on the spot (up to 2 x `distance` across), costs seconds, not its whole step cap."""

    steps: int = 300
    distance: float = 1.0

    def __post_init__(self) -> None:
        if self.steps < 0 or self.distance < 0:
            raise ValueError(f"stuck rule: steps and distance must be >= 0, got {self.steps}, {self.distance}")


class StuckWatch:
    """The positions since the last dirt visit (at most `rule.steps` + 1) and the rule's verdict on them."""

    def __init__(self, rule: StuckRule, xy: np.ndarray) -> None:
        self.rule = rule
        self.window: deque = deque([np.asarray(xy, float)], maxlen=rule.steps + 1)

    def update(self, xy: np.ndarray, visited: bool) -> bool:
        """Add this step's position (a dirt visit empties the window first); True when the robot is stuck."""
        if visited:
            self.window.clear()
        self.window.append(np.asarray(xy, float))
        if not self.rule.steps or len(self.window) <= self.rule.steps:
            return False
        xy = np.asarray(self.window)
        return bool(np.hypot(*(xy - xy.mean(0)).T).max() <= self.rule.distance)
