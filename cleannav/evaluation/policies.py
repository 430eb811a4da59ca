"""Test-protocol policies (Section IV-D): the random robot, a bump-and-turn walk, the map-knowing
oracle, and trained D3QNI2 checkpoints. Each is a callable that writes `action` into a tensordict,
builds the env it needs (`make_env`) and is reseeded per run (`reset`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type

from cleannav.checkpoints import CheckpointError
from cleannav.d3qn.factories import make_env, make_model, model_image_size
from cleannav.d3qn.policy_file import load_robot
from cleannav.navigation.contract import ReflexSet
from cleannav.navigation.motion import follow, same, wrap_angle
from cleannav.navigation.planner import Planner, plan_tour
from cleannav.navigation.reflexes import BumperTurn
from cleannav.navigation.registry import check_views, make_reflexes
from cleannav.perception import perception_size
from envs import VISIT_RADIUS, Camera, CleaningEnv, Rules, World
from envs.robot import ACTIONS, FAST, LEFT, N_ACTIONS, RIGHT, SLOW, STRAIGHT, apply_action, integrate

PERCEPTION_VARIANTS = ("own", "ground_truth")
"""What a trained robot may see in an evaluation: its own perception (what it was trained with), or the
simulator's depth and dirt (a privileged upper bound on what better perception could give it)."""


def check_known(field: str, noun: str, values: tuple[str, ...] | list[str], known: tuple[str, ...]) -> None:
    """A clear error naming the setting when `values` is empty or holds a name outside `known`."""
    if not values:
        raise ValueError(f"{field}: expected at least one of {', '.join(known)}")
    unknown = [v for v in values if v not in known]
    if unknown:
        raise ValueError(f"{field}: unknown {noun} {unknown[0]!r} (known: {', '.join(known)})")


class BlindPolicy:
    """A policy that needs no camera: its env renders nothing."""

    runs_variants = False
    """Whether it runs once per variant (`Variants`: exploration rate, reflexes, perception): trained robots do."""

    def make_env(self, world: World, max_steps: int, contact: str = "stop", perception: str = "own") -> EnvBase:
        return CleaningEnv(world, Camera(rgb=False), Rules(mode="eval", max_steps=max_steps, contact=contact))

    def describe(self) -> dict:
        """Table II's layout and k_a columns: a scripted policy was trained with neither."""
        return {"layout": "-", "k_a": "-"}

    def reset(self, seed: int, env: EnvBase) -> None:
        self.rng = np.random.default_rng(seed)

    def _set(self, td: TensorDictBase, action: int) -> TensorDictBase:
        return td.set("action", torch.tensor(action))


class RandomPolicy(BlindPolicy):
    """A uniformly random action each step (the paper's configuration #1)."""

    driver = "random"

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        return self._set(td, int(self.rng.integers(N_ACTIONS)))


class BumpTurnPolicy(BlindPolicy):
    """The cheap cleaning robot's walk: straight at full speed; when the bumper is pressed, turn a random angle."""

    driver = "bump_turn"

    def reset(self, seed: int, env: EnvBase) -> None:
        super().reset(seed, env)
        self.turn = BumperTurn(self.rng)

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        turn = self.turn(td)
        if turn is not None:
            return self._set(td, turn)
        if not same(float(td["velocity"][1]), 0.0):
            return self._set(td, STRAIGHT)
        return self._set(td, FAST)


class OraclePolicy(BlindPolicy):
    """Knows the map and the dirt: a tour over free-space path lengths (nearest neighbour improved by
    2-opt and relocation moves), followed by pure pursuit with the same 7 actions. It also knows the
    obstacles' shapes: an action whose step would touch one gives way to the free action heading closest to
    the path's carrot, or, pressed with no free step, to the turn towards the nearer free heading (the base
    turns in place), so the oracle never presses on. Its steps are the floor that no camera-based policy
    can beat."""

    driver = "oracle"
    lookahead = 0.5
    """Pure-pursuit carrot distance (m), beyond the 0.38 m turning radius at 0.2 m/s and pi/6 rad/s."""

    def reset(self, seed: int, env: EnvBase) -> None:
        super().reset(seed, env)
        world = env.world
        self.env = env
        self.planner = Planner(world)
        self.spots = world.dirt_centers
        self.visited = np.zeros(len(self.spots), bool)
        self.order: list[int] | None = None
        self.path, self.index, self.contacts, self.target = np.zeros((0, 2)), 0, 0, -1

    def _plan(self, pose: np.ndarray) -> None:
        points = np.concatenate([pose[None, :2], self.spots])
        self.order = [i - 1 for i in plan_tour(self.planner.distance_matrix(points))]

    def _replan(self, pose: np.ndarray) -> None:
        left = [i for i in self.order if not self.visited[i]]
        self.target = left[0] if left else -1
        if self.target >= 0:
            self.path, self.index = self.planner.path(tuple(pose[:2]), tuple(self.spots[self.target])), 0

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        pose = td["pose"].double().numpy()
        v, w = (float(x) for x in td["velocity"])
        self.visited |= np.hypot(*(self.spots - pose[:2]).T) < VISIT_RADIUS
        if self.order is None:
            self._plan(pose)
        contacts = int(td["contact_steps"])
        if self.target < 0 or self.visited[self.target] or contacts > self.contacts or len(self.path) == 0:
            self._replan(pose)
        self.contacts = contacts
        if self.target < 0 or len(self.path) == 0:
            return self._set(td, self._unblocked(pose, v, w, STRAIGHT, pose[2]))
        self.index, action, heading = follow(self.path, pose, v, w, self.lookahead, self.index)
        return self._set(td, self._unblocked(pose, v, w, action, heading))

    def _free(self, pose: np.ndarray, v: float, w: float, action: int) -> np.ndarray | None:
        """The pose after `action`, or None when that step would touch an obstacle (the env's own test)."""
        after = integrate(pose, *apply_action(action, v, w))
        return None if self.env.scene.collides(after[0], after[1]) else after

    def _unblocked(self, pose: np.ndarray, v: float, w: float, action: int, heading: float) -> int:
        """`action`, or where its step would touch an obstacle the free action ending closest to `heading`;
        with none free, the turn (left or right) towards the nearer heading whose straight step is free."""
        if self._free(pose, v, w, action) is not None:
            return action
        free = [
            (abs(wrap_angle(after[2] - heading)), a)
            for a in range(N_ACTIONS)
            if (after := self._free(pose, v, w, a)) is not None
        ]
        if free:
            return min(free)[1]
        for k in range(1, 31):  # 6-degree steps, up to 180 degrees either way
            for turn, sign in ((LEFT, 1.0), (RIGHT, -1.0)):
                yaw = pose[2] + sign * k * math.pi / 30
                if self._free(np.array([pose[0], pose[1], yaw]), max(v, ACTIONS[SLOW]), 0.0, STRAIGHT) is not None:
                    return turn
        return LEFT


class CheckpointPolicy:
    """A trained D3QNI2 (a policy file or a training checkpoint) acting through the same perception stack it
    was trained with: greedily, or with a uniformly random action at a rate `epsilon` (the DQN evaluation
    convention, e.g. 0.05); with `reflex="turn"` a bumper press hands the wheels to `BumperTurn` until its turn
    is done, with `reflex="walk"` also to `Wander` after a while without dirt, with `reflex="shield"` also to
    `DepthShield` when its own depth shows an obstacle close ahead, with `reflex="explore"` to `EscapeTurn` on a
    press and `FrontierExplorer` when no dirt shows, with `MapGuard` over every other action, all on the robot's own
    map (scripted aids beside the network, not learned; `cleannav.navigation.registry.REFLEXES`). A robot trained
    with bf16 perception runs it at `auto` precision: bf16 only where the hardware has it, since emulated bf16 is
    slower than fp32."""

    runs_variants = True
    epsilon = 0.0
    reflex = "none"
    driver = "network"
    """Who chose the last action: `network`, `epsilon` (a random action), a reflex or a guard (its class name)."""

    def __init__(self, path: str | Path, device: str = "cpu") -> None:
        robot = load_robot(path, device)
        self.weights = robot.actor
        self.cfg = OmegaConf.create(robot.config)
        self.cfg.device_resolved = device
        if self.cfg.perception.get("precision") == "bf16":
            self.cfg.perception.precision = "auto"
        self.fcrno2, self.training = robot.fcrno2, robot.training
        self.path, self.actor, self.reflexes = Path(path), None, ReflexSet()  # `reset` builds a run's reflexes

    def make_env(self, world: World, max_steps: int, contact: str = "stop", perception: str = "own") -> EnvBase:
        """Its env and perception chain; `perception="ground_truth"` swaps the simulator's depth and dirt in for
        the perception it was trained with (`PERCEPTION_VARIANTS`), at the size its Q-network reads."""
        env = make_env(
            self._config(perception), self.fcrno2, mode="eval", world=world, max_steps=max_steps, contact=contact
        )
        if self.actor is None:
            self.actor = make_model(
                env, self.cfg.model.views, self.cfg.model.head, model_image_size(self.cfg, self.fcrno2)
            )
            self.actor(env.reset())
            try:
                self.actor.load_state_dict(self.weights)
            except RuntimeError as err:
                raise CheckpointError(f"{self.path}: field 'actor' does not fit its config ({err})") from err
        return env

    def _config(self, perception: str) -> DictConfig:
        check_known("perceptions", "perception", (perception,), PERCEPTION_VARIANTS)
        if perception in ("own", self.cfg.perception.name):
            return self.cfg
        camera = (self.cfg.image.height, self.cfg.image.width)
        own, new = (perception_size(p, self.fcrno2, camera) for p in (self.cfg.perception.name, perception))
        if own != new:
            raise ValueError(
                f"perceptions: {perception} hands on {new[1]} x {new[0]} images (the camera's), but "
                f"{self.path}'s Q-network reads {own[1]} x {own[0]} ({self.cfg.perception.name}'s)"
            )
        cfg = self.cfg.copy()
        cfg.perception.name = perception
        return cfg

    def describe(self) -> dict:
        """Table II's layout and k_a columns, from the config it was trained with."""
        return {"layout": self.cfg.layout.kind, "k_a": self.cfg.reward.get("k_a", "-")}

    def reset(self, seed: int, env: EnvBase) -> None:
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        check_views(self.reflex, list(self.cfg.model.views), str(self.path))
        self.reflexes = make_reflexes(self.reflex, self.rng, (self.cfg.image.height, self.cfg.image.width))

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        scripted = self.reflexes.act(td)
        self.driver = self.reflexes.driver or "network"
        if scripted is not None:
            td.set("action", torch.tensor(scripted))
        else:
            with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
                td = self.actor(td)
            if self.epsilon and self.rng.random() < self.epsilon:
                td.set("action", torch.tensor(int(self.rng.integers(N_ACTIONS))))
                self.driver = "epsilon"
        td.set("action", torch.tensor(self.reflexes.guard(td, int(td["action"]))))
        self.driver = self.reflexes.driver or self.driver
        return td


BUILTIN = {"random": RandomPolicy, "bump_turn": BumpTurnPolicy, "oracle": OraclePolicy}


def make_policy(spec: str, index: int = 0):
    """A policy by name (`random`, `bump_turn`, `oracle`) or the path of a policy file or D3QNI2 checkpoint."""
    if spec in BUILTIN:
        return BUILTIN[spec]()
    if spec.endswith(".pt") or Path(spec).exists():
        return CheckpointPolicy(spec)
    raise ValueError(
        f"policies[{index}]: unknown policy {spec!r} (known: {', '.join(BUILTIN)}, "
        f"or the path of a policy file or D3QNI2 checkpoint ending in .pt)"
    )
