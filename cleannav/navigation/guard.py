"""`MapGuard`, a `Guard` (`cleannav.navigation.contract`): the last say on every action, from the robot's own map."""

from __future__ import annotations

import numpy as np
from tensordict import TensorDictBase

from cleannav.navigation.own_map import OwnMap
from cleannav.navigation.reflexes import EscapeTurn
from envs.robot import DT, N_ACTIONS, apply_action, integrate
from envs.world import ROBOT_RADIUS


class MapGuard:
    """The last say on every action, from the robot's own map (the `FrontierExplorer`'s, which updates it): where
    `action` followed by the best next one, each held, would bring the robot within `reach` m of an obstacle cell's
    centre in `horizon` steps, the first action of the pair that stays clear longest instead (on a tie, `action`);
    where its first step already ends within reach, or while `escape` turns, `action` (getting out is
    `EscapeTurn`'s part).
    The map remembers the obstacles beside and behind the robot, which its camera no longer sees; the base cannot
    stop (v >= 0.2 m/s), so a pair of actions can slow down and then turn."""

    def __init__(
        self, own_map: OwnMap, escape: EscapeTurn | None = None, horizon: int = 8, reach: float = ROBOT_RADIUS + 0.07
    ) -> None:
        self.map, self.escape, self.horizon, self.reach = own_map, escape, horizon, reach

    def _clear_steps(self, pose: np.ndarray, v: float, w: float, first: int, obstacles: np.ndarray) -> int:
        """Steps `first` and then the best next action (each held) keep the robot clear of `obstacles`."""
        v1, w1 = apply_action(first, v, w)
        after = integrate(pose, v1, w1)
        if np.hypot(*(obstacles - after[:2]).T).min() < self.reach:
            return 0
        best = 1
        for second in range(N_ACTIONS):
            (v2, w2), here, k = apply_action(second, v1, w1), after, 1
            while k < self.horizon:
                here = integrate(here, v2, w2)
                if np.hypot(*(obstacles - here[:2]).T).min() < self.reach:
                    break
                k += 1
            best = max(best, k)
            if best >= self.horizon:
                break
        return best

    def veto(self, td: TensorDictBase, action: int) -> int:
        """`action`, or the action that keeps clear of the mapped obstacles longest."""
        if self.map.origin is None or (self.escape is not None and self.escape.acting):
            return action
        pose = td["pose"].double().numpy()
        v, w = (float(x) for x in td["velocity"])
        obstacles = self.map.obstacles_near(pose[0], pose[1], 0.4 * DT * self.horizon + self.reach + 0.1)
        if not len(obstacles):
            return action
        steps = {action: self._clear_steps(pose, v, w, action, obstacles)}
        if steps[action] >= self.horizon or steps[action] == 0:  # clear; or pressed already: EscapeTurn's part
            return action
        for other in range(N_ACTIONS):
            steps.setdefault(other, self._clear_steps(pose, v, w, other, obstacles))
        best = max(steps, key=steps.get)
        return best if steps[best] > steps[action] else action
