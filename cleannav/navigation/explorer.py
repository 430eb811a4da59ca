"""Frontier exploration (Yamauchi 1997) on the robot's own map: an `ActionSource` that drives to the nearest
remembered spot or unexplored floor when the camera shows no dirt."""

from __future__ import annotations

import numpy as np
from tensordict import TensorDictBase

from cleannav.navigation.motion import follow
from cleannav.navigation.own_map import MapMemory, OwnMap


class FrontierExplorer:
    """Frontier exploration (Yamauchi 1997) on the robot's own map (`OwnMap`: its perception's depth and dirt and
    its odometry, the env's exact `pose`), the memory a 4-frame network lacks: once its dirt view has shown no dirt
    for `patience` steps, or it has cleaned nothing for `stall` steps, it drives pure pursuit along the shortest
    seen-floor path to the nearest spot it saw and has not visited, else to the nearest floor it has not looked at,
    replanning every `replan` steps and after a press; it gives the wheels back as soon as dirt shows (and nothing
    stalls), when it arrives, or with nothing left to go to (then it starts its map over but for the floor: FCRNO2
    may miss a spot, or wall one in with an obstacle that is not there)."""

    def __init__(
        self,
        camera: tuple[int, int],
        patience: int = 10,
        stall: int = 60,
        replan: int = 10,
        dirt_pixels: int = 10,
        lookahead: float = 0.5,
        arrive: float = 0.3,
    ) -> None:
        self.memory = MapMemory(camera)
        self.patience, self.stall, self.replan = patience, stall, replan
        self.dirt_pixels, self.lookahead, self.arrive = dirt_pixels, lookahead, arrive
        self.quiet = self.idle = self.since_plan = 0
        self.path, self.goal = np.zeros((0, 2)), ""

    @property
    def map(self) -> OwnMap:
        return self.memory.map

    @property
    def pose(self) -> np.ndarray | None:
        """The pose the map last saw (the current step's start until this step is observed)."""
        return self.memory.pose

    def touched(self, pose: np.ndarray, td: TensorDictBase) -> np.ndarray:
        return self.memory.touched(pose, td)

    def _observe(self, td: TensorDictBase) -> tuple[np.ndarray, bool]:
        """Update the map and the counters; the pose, and whether the robot touched an obstacle on this step."""
        pose, pressed, cleaned = self.memory.observe(td)
        sees_dirt = int((td["dirt"] > 127).sum()) >= self.dirt_pixels if "dirt" in td.keys() else False
        self.quiet = 0 if sees_dirt else self.quiet + 1
        self.idle = 0 if cleaned else self.idle + 1
        return pose, pressed

    def _plan(self, pose: np.ndarray) -> None:
        self.path, self.goal = self.map.plan(pose)
        if not self.goal:
            self.map.look_again()
        self.since_plan = 0

    def __call__(self, td: TensorDictBase) -> int | None:
        pose, pressed = self._observe(td)
        if self.quiet < self.patience and self.idle < self.stall:
            self.path, self.goal = np.zeros((0, 2)), ""
            return None
        if len(self.path) and np.hypot(*(self.path[-1] - pose[:2])) < self.arrive:
            if self.goal == "frontier":
                window, mask = self.map.around(*self.path[-1], 0.5)
                self.map.explored[window] |= mask
            self.path = np.zeros((0, 2))
        self.since_plan += 1
        if not len(self.path) or pressed or self.since_plan >= self.replan:
            self._plan(pose)
        if not len(self.path):
            return None
        v, w = (float(x) for x in td["velocity"])
        return follow(self.path, pose, v, w, self.lookahead)[1]
