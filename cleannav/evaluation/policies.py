"""Test-protocol policies (Section IV-D): the random robot, a bump-and-turn walk, a steer-at-dirt rule, the
map-knowing oracle, and trained D3QNI2 checkpoints. Each is a callable that writes `action` into a tensordict,
builds the env it needs (`make_env`) and is reseeded per run (`reset`)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.envs import EnvBase, ExplorationType, SerialEnv, set_exploration_type

from cleannav.checkpoints import CheckpointError
from cleannav.d3qn.factories import env_settings, make_model, model_image_size, perceiving
from cleannav.d3qn.policy_file import load_robot
from cleannav.fcrno2.network import load_fcrno2
from cleannav.navigation.contract import ReflexSet
from cleannav.navigation.motion import follow, straight_on, wrap_angle
from cleannav.navigation.planner import Planner, plan_tour
from cleannav.navigation.reflexes import BumperTurn
from cleannav.navigation.registry import check_views, make_reflexes
from cleannav.navigation.seeker import DirtSeeker
from cleannav.perception import Perception, perception_size
from envs import VISIT_RADIUS, Camera, CleaningEnv, DirtReward, Rules, World
from envs.robot import ACTIONS, LEFT, N_ACTIONS, RIGHT, SLOW, STRAIGHT, apply_action, integrate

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


VARIANT_KINDS = ("epsilons", "reflexes", "perceptions")
"""The settings an evaluation may vary per row (`cleannav.evaluation.protocol.Variants`)."""
SCRIPTED_EYES = "pretrained/generalist.pt"
"""Whose FCRNO2 the scripted policies see with when they need a camera (dirt_seeker; random with a reflex): the
shipped generalist's, so a scripted row sees what the network rows see (a policy file or an FCRNO2 checkpoint)."""


class ScriptedPolicy:
    """A scripted policy: blind (its env renders nothing) unless it needs a camera (`sees`), then seeing with the
    FCRNO2 of `eyes` (`SCRIPTED_EYES`). The reflexes of `reflex` (`cleannav.navigation.registry.REFLEXES`) act
    before its own choice (`choose`) and guard it, as they do for a trained robot."""

    variants: tuple[str, ...] = ()
    """Which of `VARIANT_KINDS` it runs once per value of (`Variants`); the rest stay at their defaults."""
    epsilon, reflex, perception = 0.0, "none", "own"
    driver = "scripted"
    """Who chose the last action: the policy itself (its name), a reflex or a guard (its class name)."""

    def __init__(self, eyes: str | Path = SCRIPTED_EYES) -> None:
        self.eyes, self.fcrno2, self.reflexes = Path(eyes), None, ReflexSet()

    def sees(self) -> bool:
        """Whether it runs with a camera and the perception chain (its reflexes read the views)."""
        return self.reflex != "none"

    def make_env(self, world: World, max_steps: int, contact: str = "stop", perception: str = "own") -> EnvBase:
        """A blind CleaningEnv, or with `sees` the camera and perception chain: `own` its eyes' FCRNO2 on the
        camera's pixels, `ground_truth` the simulator's depth and dirt, at the camera size FCRNO2 reads."""
        return self.make_runs(world, max_steps, [0], contact, perception)[0]

    def make_runs(
        self, world: World, max_steps: int, seeds: list[int], contact: str = "stop", perception: str = "own"
    ) -> tuple[EnvBase, list[CleaningEnv]]:
        """One CleaningEnv per run seed, side by side in one env (`lockstep`) under the perception chain when it
        `sees`; the env and the runs' CleaningEnvs."""
        rules = Rules(mode="eval", max_steps=max_steps, contact=contact)
        if not self.sees():
            return lockstep(
                [functools.partial(CleaningEnv, world, Camera(rgb=False), rules, seed=seed) for seed in seeds]
            )
        fcrno2 = self._fcrno2()
        h, w = fcrno2.config.input_size
        truth = perception == "ground_truth"
        camera = Camera(w, h, depth_gt=truth, dirt_gt=truth)
        chain = Perception("ground_truth" if truth else "fcrno2", None if truth else fcrno2, views=self.views())
        runs = [functools.partial(CleaningEnv, world, camera, rules, DirtReward(), seed=seed) for seed in seeds]
        return lockstep(runs, chain, camera)

    def views(self) -> tuple[str, ...]:
        """The views its perception hands on: the depth and dirt that its eyes' FCRNO2 predicts."""
        return tuple(v for v in ("depth", "dirt") if v in self._fcrno2().config.tasks)

    def _fcrno2(self):
        if self.fcrno2 is None:
            self.fcrno2 = load_fcrno2(self.eyes)
        return self.fcrno2

    def check(self, index: int, reflex: str, perception: str) -> None:
        """A clear error naming the setting when it cannot run `reflex` (the views it reads) before any run."""
        if reflex != "none":
            check_views(reflex, self.views(), f"{self.eyes}'s FCRNO2 (scripted_eyes)")

    def fit(self, world: World, max_steps: int, contact: str, perception: str) -> None:
        """Whatever must hold before an evaluation writes anything (nothing for a scripted policy)."""

    def describe(self) -> dict:
        """Table II's layout and k_a columns: a scripted policy was trained with neither."""
        return {"layout": "-", "k_a": "-"}

    def reset(self, seed: int, env: EnvBase) -> None:
        self.rng = np.random.default_rng(seed)
        camera = (env.scene.height, env.scene.width) if self.sees() else None
        self.reflexes = make_reflexes(self.reflex, self.rng, camera) if self.sees() else ReflexSet()

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        """One step of one run: `prepare`, then `act`, its action written into `td`."""
        self.prepare(td)
        return self._set(td, self.act(td))

    def prepare(self, td: TensorDictBase) -> None:
        """What it computes for a whole batch of runs' steps at once before each run's `act` (nothing here)."""

    def act(self, td: TensorDictBase) -> int:
        """One run's action for the step: its reflexes', else its own `choose`, then the guards' say."""
        action, self.driver = self.reflexes.drive(td, self.choose)
        return action

    def _set(self, td: TensorDictBase, action: int) -> TensorDictBase:
        return td.set("action", torch.tensor(action))

    def choose(self, td: TensorDictBase) -> tuple[int, str]:
        """Its own action for the step, and its name (who chose it)."""
        raise NotImplementedError


class RandomPolicy(ScriptedPolicy):
    """A uniformly random action each step (the paper's configuration #1); with a reflex, the reflexes act first."""

    variants = ("reflexes",)
    driver = "random"

    def choose(self, td: TensorDictBase) -> tuple[int, str]:
        return int(self.rng.integers(N_ACTIONS)), "random"


class DirtSeekerPolicy(ScriptedPolicy):
    """Steers at the dirt its eyes' FCRNO2 shows (`cleannav.navigation.seeker.DirtSeeker`), else straight ahead: the
    scripted camera baseline that a learned robot on the same dirt view must beat."""

    variants = ("reflexes", "perceptions")
    driver = "dirt_seeker"

    def sees(self) -> bool:
        return True

    def check(self, index: int, reflex: str, perception: str) -> None:
        if "dirt" not in self.views():
            raise ValueError(f"policies[{index}]: dirt_seeker reads the dirt view, which {self.eyes}'s FCRN lacks")
        super().check(index, reflex, perception)

    def reset(self, seed: int, env: EnvBase) -> None:
        super().reset(seed, env)
        self.seeker = DirtSeeker()

    def choose(self, td: TensorDictBase) -> tuple[int, str]:
        return self.seeker(td), "dirt_seeker"


class BumpTurnPolicy(ScriptedPolicy):
    """The cheap cleaning robot's walk: straight at full speed; when the bumper is pressed, turn a random angle."""

    driver = "bump_turn"

    def reset(self, seed: int, env: EnvBase) -> None:
        super().reset(seed, env)
        self.turn = BumperTurn(self.rng)

    def act(self, td: TensorDictBase) -> int:
        turn = self.turn(td)
        if turn is not None:
            return turn
        return straight_on(float(td["velocity"][1]))


class OraclePolicy(ScriptedPolicy):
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

    def act(self, td: TensorDictBase) -> int:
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
            return self._unblocked(pose, v, w, STRAIGHT, pose[2])
        self.index, action, heading = follow(self.path, pose, v, w, self.lookahead, self.index)
        return self._unblocked(pose, v, w, action, heading)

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

    variants = VARIANT_KINDS
    epsilon, reflex, perception = 0.0, "none", "own"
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
        return self.make_runs(world, max_steps, [0], contact, perception)[0]

    def make_runs(
        self, world: World, max_steps: int, seeds: list[int], contact: str = "stop", perception: str = "own"
    ) -> tuple[EnvBase, list[CleaningEnv]]:
        """One CleaningEnv per run seed, side by side in one env (`lockstep`) under its perception chain; the env
        and the runs' CleaningEnvs. Its Q-network is built, and its weights fitted, on the first call."""
        settings = env_settings(self._config(perception), self.fcrno2, "eval", world, max_steps, contact)
        parts = (settings["world"], settings["camera"], settings["rules"], settings["reward"])
        runs = [functools.partial(CleaningEnv, *parts, seed=seed) for seed in seeds]
        env, runs = lockstep(runs, settings["perception"], settings["camera"])
        if self.actor is None:
            self.actor = make_model(
                env, self.cfg.model.views, self.cfg.model.head, model_image_size(self.cfg, self.fcrno2)
            )
            self.actor(env.reset())
            try:
                self.actor.load_state_dict(self.weights)
            except RuntimeError as err:
                raise CheckpointError(f"{self.path}: field 'actor' does not fit its config ({err})") from err
        return env, runs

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

    def fit(self, world: World, max_steps: int, contact: str, perception: str) -> None:
        """Its Q-network built and its weights fitted (a `CheckpointError` naming the file otherwise), once."""
        if self.actor is None:
            self.make_env(world, max_steps, contact, perception).close()

    def describe(self) -> dict:
        """Table II's layout and k_a columns, from the config it was trained with."""
        return {"layout": self.cfg.layout.kind, "k_a": self.cfg.reward.get("k_a", "-")}

    def sees(self) -> bool:
        return True

    def check(self, index: int, reflex: str, perception: str) -> None:
        """A clear error naming the setting when it cannot run `reflex` or `perception`, before any run."""
        check_views(reflex, list(self.cfg.model.views), f"{self.path}'s Q-network")
        self._config(perception)

    def reset(self, seed: int, env: EnvBase) -> None:
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        check_views(self.reflex, list(self.cfg.model.views), f"{self.path}'s Q-network")
        self.reflexes = make_reflexes(self.reflex, self.rng, (self.cfg.image.height, self.cfg.image.width))

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        """One step of one run: its action written into `td` (the network runs only where no reflex acts)."""
        return td.set("action", torch.tensor(self.act(td)))

    def prepare(self, td: TensorDictBase) -> None:
        """The Q-network on a batch of runs' steps at once: `action_value` and the greedy `action` of each."""
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            self.actor(td)

    def act(self, td: TensorDictBase) -> int:
        """One run's action for the step: its reflexes', else `choose`'s, then the guards' say."""
        action, self.driver = self.reflexes.drive(td, self.choose)
        return action

    def choose(self, td: TensorDictBase) -> tuple[int, str]:
        """The network's greedy action (from `prepare`, run here for a step it did not see), or at rate `epsilon` a
        random one."""
        if "action_value" not in td.keys():
            self.prepare(td)
        if self.epsilon and self.rng.random() < self.epsilon:
            return int(self.rng.integers(N_ACTIONS)), "epsilon"
        return int(td["action"]), "network"


def lockstep(
    runs: list[Callable[[], CleaningEnv]], perception: Perception | None = None, camera: Camera | None = None
) -> tuple[EnvBase, list[CleaningEnv]]:
    """The runs' CleaningEnvs (`runs` makes each) as one env: the one itself, or several side by side in this
    process (TorchRL's `SerialEnv`, stepped together, so their perception and Q-network see one batch a step), under
    `perception`'s chain for `camera` when given (`cleannav.d3qn.factories.perceiving`); and the CleaningEnvs."""
    if len(runs) == 1:
        base = runs[0]()
        envs = [base]
    else:
        makers = [_Kept(make) for make in runs]
        base = SerialEnv(len(makers), makers)
        base.start()
        envs = [maker.env for maker in makers]
    return (base if perception is None else perceiving(base, perception, camera)), envs


class _Kept:
    """An env maker that keeps the last env it made (TorchRL's `SerialEnv` makes one to read the specs, closes it,
    then makes the one it steps)."""

    def __init__(self, make: Callable[[], CleaningEnv]) -> None:
        self.make, self.env = make, None

    def __call__(self) -> CleaningEnv:
        self.env = self.make()
        return self.env


BUILTIN = {"random": RandomPolicy, "bump_turn": BumpTurnPolicy, "dirt_seeker": DirtSeekerPolicy, "oracle": OraclePolicy}


def make_policy(spec: str, index: int = 0, eyes: str | Path = SCRIPTED_EYES):
    """A policy by name (`random`, `bump_turn`, `dirt_seeker`, `oracle`; the scripted ones that need a camera see
    with the FCRNO2 of `eyes`) or the path of a policy file or D3QNI2 checkpoint."""
    if spec in BUILTIN:
        return BUILTIN[spec](eyes)
    if spec.endswith(".pt") or Path(spec).exists():
        return CheckpointPolicy(spec)
    raise ValueError(
        f"policies[{index}]: unknown policy {spec!r} (known: {', '.join(BUILTIN)}, "
        f"or the path of a policy file or D3QNI2 checkpoint ending in .pt)"
    )
