"""`CleaningEnv`: the paper's cleaning task (Sections III-A, III-G, IV-B, IV-D) as a TorchRL environment."""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from envs.geometry import FreeSpace
from envs.layouts import LayoutSchedule
from envs.reward import DirtReward, StepRecord
from envs.robot import DT, INITIAL_VELOCITY, N_ACTIONS, apply_action, integrate
from envs.scene import Scene
from envs.stuck import StuckRule, StuckWatch
from envs.world import ROBOT_RADIUS, VISIT_RADIUS, World, load_world, same_room

DIRT_CROP_TOP = 0.4
"""The top 40 % of every dirt image is blank: walls, not floor (Section III-F)."""
MODES = ("train", "eval")
BUMP_RULES = ("end", "continue")
CONTACT_MODELS = ("stop", "slide")
DEFAULT_MAX_STEPS = {"train": 500, "eval": 100_000}
FREE_START_MARGIN = 0.05
"""Random starts keep 5 cm beyond the robot's radius from everything (the free-space grid's step)."""


@dataclasses.dataclass
class Episode:
    """The mutable state of one episode (kept off the `nn.Module` attributes, which are slow to set)."""

    pose: np.ndarray
    centers: np.ndarray
    visited: np.ndarray
    v: float = INITIAL_VELOCITY[0]
    w: float = INITIAL_VELOCITY[1]
    steps: int = 0
    bumps: int = 0
    """Bump events: steps whose motion touches an obstacle when the step before did not (a bumper press)."""
    contact_steps: int = 0
    """Every step whose motion touches an obstacle."""
    contact: bool = False
    distance: float = math.inf
    at_start: int = 0
    """Spots already within reach at the reset (not counted as visited by the episode)."""

    def closest(self) -> float:
        """Distance from the robot's centre to the closest unvisited dirt spot (inf if none)."""
        left = self.centers[~self.visited]
        if len(left) == 0:
            return math.inf
        return float(np.hypot(left[:, 0] - self.pose[0], left[:, 1] - self.pose[1]).min())

    def visit(self) -> np.ndarray:
        """Mark the unvisited spots within the visit radius as visited; return their indices."""
        near = np.hypot(self.centers[:, 0] - self.pose[0], self.centers[:, 1] - self.pose[1]) < VISIT_RADIUS
        new = np.flatnonzero(near & ~self.visited)
        self.visited[new] = True
        return new


@dataclasses.dataclass(frozen=True)
class Camera:
    """What the robot's camera renders each step: `width` x `height` RGB (`rgb`), and the simulator's depth and dirt
    truth (`depth_gt`, `dirt_gt`; each costs renders)."""

    width: int = 160
    height: int = 128
    rgb: bool = True
    depth_gt: bool = False
    dirt_gt: bool = False

    def __post_init__(self) -> None:
        if self.width < 8 or self.height < 8:
            raise ValueError(f"width, height: images need at least 8 x 8 pixels, got {self.width} x {self.height}")


@dataclasses.dataclass(frozen=True)
class Rules:
    """How an episode runs: `mode` (train or eval), its step cap (`max_steps`; None: 500 in train, 100,000 in
    eval), what a contact does in training (`bump`: end the episode, the paper's, or continue) and where it leaves
    the robot (`contact`: stop or slide), the share of training episodes from a random free pose (`random_starts`)
    and the stuck rule that ends a training episode (`stuck`; never by default)."""

    mode: str = "train"
    max_steps: int | None = None
    bump: str = "end"
    contact: str = "stop"
    random_starts: float = 0.0
    stuck: StuckRule = StuckRule(0)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode: expected one of {MODES}, got {self.mode!r}")
        if self.bump not in BUMP_RULES:
            raise ValueError(f"bump: expected one of {BUMP_RULES}, got {self.bump!r}")
        if self.contact not in CONTACT_MODELS:
            raise ValueError(f"contact: expected one of {CONTACT_MODELS}, got {self.contact!r}")
        if not 0.0 <= self.random_starts <= 1.0:
            raise ValueError(f"random_starts: expected a share in [0, 1], got {self.random_starts}")
        if self.steps() < 1:
            raise ValueError(f"max_steps: must be at least 1, got {self.max_steps}")

    def steps(self) -> int:
        """The step cap in force."""
        return DEFAULT_MAX_STEPS[self.mode] if self.max_steps is None else int(self.max_steps)


class CleaningEnv(EnvBase):
    """A TurtleBot-like robot with one forward RGB camera looking for floor dirt in a pybullet room; what it renders
    is `camera` (`Camera`), how an episode runs is `rules` (`Rules`).

    Observations: `pixels` (H, W, 3) uint8 when `rgb`; `depth_gt` (1, H, W) metres and `dirt_gt`
    (1, H, W) in 0..1 (the frame with dirt minus the frame without it, top 40 % blank) when enabled;
    `pose` (x, y, yaw), `velocity` (v, w), `dirt_left`, `contact` (the bumper: this step's motion touched
    an obstacle), and the episode's counts so far: `bumps` and `dirt_visited` (spots visited by its steps;
    a spot within reach at the reset is not counted).

    A step whose motion would touch an obstacle is a contact step, rewarded -10 (Eq. 6); its heading still
    turns by w * dt (a round base turns in place, so a robot that always drives forward can free itself).
    Where the robot goes is the `contact` model: `stop` keeps it at its last collision-free position;
    `slide` drives it up to the contact and along the surface by the step's tangential part
    (`Scene.slide`), as a Gazebo robot scrapes along a wall it meets obliquely; head-on both stay. `bumps` counts
    bump events, the first step of each contact (a bumper press, as the paper counts them);
    `contact_steps` counts every contact step.

    Modes: `train` with `bump="end"` (the paper's) ends the episode on the first contact; with
    `bump="continue"` it goes on, -10 on every contact step. `eval` always goes on. An episode
    terminates when every dirt spot is visited and is truncated after `max_steps` (500 in train,
    100,000 in eval). In `train` mode a share `random_starts` of the episodes starts from a random
    reachable free pose instead of the world's start. A reset tensordict may carry `start_pose`
    (x, y, yaw) to start anywhere (dataset collection does); the caller makes sure it is collision-free.
    `stuck` (train mode; `StuckRule(0)`, the default, never) ends a training episode in which the robot
    stays near one point with no dirt visited, with the collision penalty: circling, which the paper's
    reward pays (a slow circle about +0.012 a step: approach earns k_c = 2, retreat only k_a = -1), is then
    learned to be as bad as a bump.
    `worker` is the env's index among a `ParallelEnv`'s workers: given every worker's `resume_state()` in
    a list, `load_resume_state` picks its own.
    """

    batch_locked = True

    def __init__(
        self,
        world: str | Path | World = "train",
        camera: Camera = Camera(),
        rules: Rules = Rules(),
        reward: Callable[[StepRecord], float] | None = None,
        layout: LayoutSchedule | None = None,
        seed: int | None = None,
        device: str = "cpu",
        worker: int = 0,
    ) -> None:
        super().__init__(device=device, batch_size=torch.Size([]))
        self.base_world = world if isinstance(world, World) else load_world(world)
        self.mode, self.max_steps, self.bump, self.random_starts = (
            rules.mode,
            rules.steps(),
            rules.bump,
            rules.random_starts,
        )
        self.stuck = rules.stuck if rules.mode == "train" else StuckRule(0)
        self.contact = rules.contact
        self.worker = worker
        self._free: dict[str, FreeSpace] = {}
        self.rgb, self.depth_gt, self.dirt_gt = camera.rgb, camera.depth_gt, camera.dirt_gt
        self.reward_fn = reward if reward is not None else DirtReward()
        self.layout = layout if layout is not None else LayoutSchedule()
        self.scene = Scene(self.base_world, camera.width, camera.height)
        self.world = self.base_world
        self._episode = 0
        self._rng = np.random.default_rng(seed)
        self._before_reset: dict | None = None
        self._make_specs(camera.width, camera.height)

    def _make_specs(self, width: int, height: int) -> None:
        obs = {
            "pose": Unbounded((3,), dtype=torch.float32),
            "velocity": Unbounded((2,), dtype=torch.float32),
            "dirt_left": Unbounded((1,), dtype=torch.int64),
            "bumps": Unbounded((1,), dtype=torch.int64),
            "contact_steps": Unbounded((1,), dtype=torch.int64),
            "contact": Categorical(2, (1,), dtype=torch.bool),
            "dirt_visited": Unbounded((1,), dtype=torch.int64),
        }
        if self.rgb:
            obs["pixels"] = Bounded(0, 255, (height, width, 3), dtype=torch.uint8)
        if self.depth_gt:
            obs["depth_gt"] = Unbounded((1, height, width), dtype=torch.float32)
        if self.dirt_gt:
            obs["dirt_gt"] = Bounded(0.0, 1.0, (1, height, width), dtype=torch.float32)
        self.observation_spec = Composite(obs, device=self.device)
        self.action_spec = Categorical(N_ACTIONS, device=self.device)
        self.reward_spec = Unbounded((1,), dtype=torch.float32, device=self.device)
        flag = Categorical(2, (1,), dtype=torch.bool, device=self.device)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), device=self.device)

    def _set_seed(self, seed: int | None) -> None:
        self._rng = np.random.default_rng(seed)

    def _visit(self) -> int:
        """Visit the spots in reach, hide them from the camera, and return how many there were."""
        new = self._ep.visit()
        for i in new:
            self.scene.show_dirt(int(i), False)
        return len(new)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        self._before_reset = self._snapshot()
        world = self.layout.layout(self.base_world, self._episode, self._rng)
        if not same_room(world, self.world):  # a procedural room: a new scene
            self.scene.close()
            self.scene = Scene(world, self.scene.width, self.scene.height)
            self._free.clear()
            self.world = world
        elif world is not self.world:
            self.scene.set_dirt(world)
            self.world = world
        else:
            for i in range(len(world.dirt)):
                self.scene.show_dirt(i, True)
        self._episode += 1
        start = world.start
        yaw = start.yaw if start.yaw is not None else float(self._rng.uniform(-math.pi, math.pi))
        pose = np.array([start.x, start.y, yaw])
        if self.mode == "train" and self.random_starts and self._rng.random() < self.random_starts:
            pose = self._free_pose(world)
        if tensordict is not None and "start_pose" in tensordict.keys():
            pose = tensordict["start_pose"].double().numpy().reshape(3)
        self._ep = Episode(pose, world.dirt_centers, np.zeros(len(world.dirt), bool))
        self._ep.at_start = self._visit()
        self._ep.distance = self._ep.closest()
        self._watch = StuckWatch(self.stuck, pose[:2])
        out = self._observation()
        out.update(self._flags(False, False))
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        ep = self._ep
        before = ep.pose
        ep.v, ep.w = apply_action(int(tensordict["action"]), ep.v, ep.w)
        new_pose = integrate(ep.pose, ep.v, ep.w)
        bumped = self.scene.collides(new_pose[0], new_pose[1])
        if bumped:
            ep.bumps += not ep.contact
            ep.contact_steps += 1
            xy = ep.pose[:2] if self.contact == "stop" else self.scene.slide(ep.pose[:2], new_pose[:2])
            ep.pose = np.array([xy[0], xy[1], new_pose[2]])
        else:
            ep.pose = new_pose
        ep.contact = bumped
        ep.steps += 1
        visited = self._visit()
        distance = ep.closest()
        stuck = self._watch.update(ep.pose[:2], visited > 0)
        reward = self.reward_fn(StepRecord(before, ep.pose, ep.v, ep.w, ep.distance, distance, visited, bumped, stuck))
        ep.distance = distance
        terminated = bool(ep.visited.all()) or (bumped and self.mode == "train" and self.bump == "end") or stuck
        truncated = not terminated and ep.steps >= self.max_steps
        out = self._observation()
        out.update(self._flags(terminated, truncated))
        out.set("reward", torch.tensor([reward], dtype=torch.float32, device=self.device))
        return out

    def _free_pose(self, world: World) -> np.ndarray:
        """A random pose whose centre the robot can reach from the world's start, with a random yaw."""
        if world.name not in self._free:
            self._free[world.name] = FreeSpace(world, ROBOT_RADIUS + FREE_START_MARGIN)
        return self._free[world.name].random_pose(self._rng)

    def _flags(self, terminated: bool, truncated: bool) -> dict[str, torch.Tensor]:
        def flag(value: bool) -> torch.Tensor:
            return torch.tensor([value], dtype=torch.bool, device=self.device)

        return {"terminated": flag(terminated), "truncated": flag(truncated), "done": flag(terminated or truncated)}

    def _observation(self) -> TensorDict:
        ep = self._ep
        obs = {
            "pose": torch.tensor(ep.pose, dtype=torch.float32),
            "velocity": torch.tensor([ep.v, ep.w], dtype=torch.float32),
            "dirt_left": torch.tensor([int((~ep.visited).sum())], dtype=torch.int64),
            "bumps": torch.tensor([ep.bumps], dtype=torch.int64),
            "contact_steps": torch.tensor([ep.contact_steps], dtype=torch.int64),
            "contact": torch.tensor([ep.contact], dtype=torch.bool),
            "dirt_visited": torch.tensor([int(ep.visited.sum()) - ep.at_start], dtype=torch.int64),
        }
        if self.rgb or self.depth_gt or self.dirt_gt:
            rgb, depth = self.scene.render(ep.pose, depth=self.depth_gt)
            if self.rgb:
                obs["pixels"] = torch.from_numpy(rgb)
            if self.depth_gt:
                obs["depth_gt"] = torch.from_numpy(depth)[None]
            if self.dirt_gt:
                obs["dirt_gt"] = torch.from_numpy(self._dirt_image(rgb))[None]
        return TensorDict(obs, batch_size=[], device=self.device)

    def _dirt_image(self, rgb: np.ndarray) -> np.ndarray:
        """The paper's dirt truth (Section IV-A): |frame with dirt - frame without|, top 40 % blank."""
        clean = self.scene.render_clean(self._ep.pose, ~self._ep.visited)
        diff = np.abs(rgb.astype(np.int16) - clean.astype(np.int16)).max(axis=-1).astype(np.float32) / 255.0
        diff[: int(round(DIRT_CROP_TOP * diff.shape[0]))] = 0.0
        return diff

    def resume_state(self) -> dict:
        """What replays the current episode from its reset, for checkpoints: the random state (start yaw,
        layouts), the episode counter and the layout in use, all as they were just before that reset."""
        return copy.deepcopy(self._before_reset) if self._before_reset is not None else self._snapshot()

    def _snapshot(self) -> dict:
        return {
            "rng": copy.deepcopy(self._rng.bit_generator.state),
            "episode": self._episode,
            "layout": self.layout.state(),
        }

    def load_resume_state(self, state: dict | list[dict]) -> None:
        """Restore `resume_state()` (this worker's, from a list of all workers'): the next reset starts the
        episode it was taken in, as it started then."""
        if isinstance(state, list):
            state = state[self.worker]
        self._rng.bit_generator.state = state["rng"]
        self._episode = state["episode"]
        self.layout.load_state(self.base_world, state["layout"])

    @property
    def sim_seconds(self) -> float:
        """Simulated time of the current episode so far."""
        return self._ep.steps * DT

    def close(self, *, raise_if_closed: bool = True) -> None:
        if "scene" in self.__dict__:
            self.scene.close()
        super().close(raise_if_closed=raise_if_closed)
