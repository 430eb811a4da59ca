"""Scripted reflexes beside a trained network (a cheap cleaning robot's firmware, not learned): a bumper turn,
a restless walk, and a depth shield that turns away from what the robot's own depth image shows close ahead.
Each is called every step with the env's tensordict and returns an action while it holds the wheels, else None."""

from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDictBase

from cleannav.own_map import OwnMap, camera_rays
from envs.robot import ACTIONS, DT, FAST, LEFT, N_ACTIONS, RIGHT, SLOW, STRAIGHT, TURNS, apply_action, integrate
from envs.scene import CAMERA_HEIGHT
from envs.world import ROBOT_RADIUS
from modules.d3qn import DEPTH_SCALE_M, VIEWS


def _same(a: float, b: float) -> bool:
    """Speeds arrive as float32: compare them with a tolerance."""
    return abs(a - b) < 1e-5


def wrap_angle(a: float) -> float:
    """An angle wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def pursue(v: float, w: float, error: float) -> int:
    """Pure pursuit's action for a heading `error` (rad) to the carrot: slow down for a sharp turn, then set the
    turn rate nearest 2 x error, then the speed."""
    want_w = min(TURNS, key=lambda a: abs(ACTIONS[a] - 2.0 * error))
    want_v = FAST if abs(error) < 0.3 else SLOW
    if want_v == SLOW and not _same(v, ACTIONS[SLOW]):
        return SLOW
    if not _same(ACTIONS[want_w], w):
        return want_w
    if not _same(ACTIONS[want_v], v):
        return want_v
    return want_w


def _turn(v: float, w: float, action: int) -> int:
    """The next action of a slow hard turn `action` (LEFT or RIGHT) at (v, w): the turn rate, then the slow speed."""
    if not _same(w, ACTIONS[action]):
        return action
    return action if _same(v, ACTIONS[SLOW]) else SLOW


class BumperTurn:
    """The cheap cleaning robot's reflex: on a bumper press (a new contact step) turn a random 45-180 degrees,
    left or right at random, at the slow speed. `__call__` gives one robot's action while it turns, else None;
    `actions` does the same for a batch of robots (a training `ParallelEnv`'s), -1 where it does not act, and
    drops a turn when its robot's episode starts over (its contact count falls)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng, self.contacts, self.turn_steps, self.turn_action = rng, None, None, None

    def actions(self, contacts: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Actions (-1: none) for robots whose `contact_steps` are `contacts` (n,) and (v, w) `velocity` (n, 2)."""
        if self.contacts is None:
            self.contacts, self.turn_steps = np.zeros_like(contacts), np.zeros_like(contacts)
            self.turn_action = np.full_like(contacts, LEFT)
        self.turn_steps[contacts < self.contacts] = 0  # a new episode
        for i in np.flatnonzero((contacts > self.contacts) & (self.turn_steps == 0)):  # the bumper is pressed
            angle = self.rng.uniform(math.pi / 4, math.pi)
            self.turn_action[i] = LEFT if self.rng.random() < 0.5 else RIGHT
            self.turn_steps[i] = int(math.ceil(angle / (ACTIONS[LEFT] * DT)))
        self.contacts = contacts.copy()
        out = np.full_like(contacts, -1)
        for i in np.flatnonzero(self.turn_steps > 0):
            self.turn_steps[i] -= 1
            out[i] = _turn(*(float(x) for x in velocity[i]), int(self.turn_action[i]))
        return out

    def __call__(self, td: TensorDictBase) -> int | None:
        action = int(self.actions(td["contact_steps"].reshape(1).numpy(), td["velocity"].reshape(1, 2).numpy())[0])
        return None if action < 0 else action


class Wander:
    """A restless reflex: after `patience` steps in which no dirt was cleaned, `steps` steps of bump_turn's
    straight walk at full speed (the robot's dirt sensor, `dirt_left`, tells it when it cleaned a spot)."""

    def __init__(self, patience: int = 150, steps: int = 100) -> None:
        self.patience, self.steps, self.left, self.idle, self.walking = patience, steps, None, 0, 0

    def __call__(self, td: TensorDictBase) -> int | None:
        left = int(td["dirt_left"])
        cleaned = self.left is not None and left < self.left
        self.left, self.idle = left, 0 if cleaned else self.idle + (self.walking == 0)  # a walk's steps not counted
        if cleaned:
            self.walking = 0
        elif self.walking == 0 and self.idle >= self.patience:
            self.walking, self.idle = self.steps, 0
        if self.walking == 0:
            return None
        self.walking -= 1
        return FAST if _same(float(td["velocity"][1]), 0.0) else STRAIGHT


class DepthShield:
    """Turns away before a contact, from the robot's own depth image (the newest `depth` frame the Q-network
    sees, FCRNO2's or the simulator's): a pixel is an obstacle where it lies above the horizon or at least
    `rise` m above the floor that a level camera `CAMERA_HEIGHT` m up would see there; it is ahead where it lies
    within the robot's radius plus `margin` of its straight path. With `min_pixels` such pixels closer than
    `stop` m it takes the wheels for a slow hard turn towards the side whose columns see farther (a tie: the way
    it turns already, left when straight), and keeps it until none is closer than `clear` m.

    The distances follow the base (no rotation in place, v >= 0.2 m/s): a slow hard turn has a 0.38 m radius,
    so a quarter turn away from a wall ahead needs 0.38 m + the 0.18 m radius; `stop` adds two steps at full
    speed (0.16 m). Depth closer than the 0.4 m blind range arrives as 0 (Xie et al.) and counts as 0.4 m.
    """

    def __init__(self, camera: tuple[int, int], stop: float = 0.75, clear: float = 1.0, margin: float = 0.05,
                 rise: float = 0.06, min_pixels: int = 40) -> None:
        self.camera, self.stop, self.clear, self.margin = camera, stop, clear, margin
        self.rise, self.min_pixels, self.turning, self._grid = rise, min_pixels, None, None

    def _rays(self, h: int, w: int) -> tuple[torch.Tensor, torch.Tensor]:
        if self._grid is None or self._grid[0].shape != (h, w):
            self._grid = camera_rays(h, w, self.camera)
        return self._grid

    def obstacle_range(self, depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(z of each obstacle pixel ahead, inf elsewhere; each column's nearest obstacle z) from a uint8 frame."""
        z = depth.reshape(depth.shape[-2:]).float() / VIEWS["depth"].scale * DEPTH_SCALE_M
        z = torch.where(z > 0, z, torch.full_like(z, 0.4))
        ray_x, ray_y = self._rays(*z.shape)
        obstacle = (ray_y <= 0) | (ray_y * z < CAMERA_HEIGHT - self.rise)
        obstacle_z = torch.where(obstacle, z, torch.full_like(z, math.inf))
        ahead = (ray_x * z).abs() < ROBOT_RADIUS + self.margin
        return torch.where(ahead, obstacle_z, torch.full_like(z, math.inf)), obstacle_z.amin(0)

    def __call__(self, td: TensorDictBase) -> int | None:
        ahead, columns = self.obstacle_range(td["depth"])
        limit = self.clear if self.turning is not None else self.stop
        if int((ahead < limit).sum()) < self.min_pixels:
            self.turning = None
            return None
        v, w = (float(x) for x in td["velocity"])
        if self.turning is None:
            half = columns.shape[0] // 2
            far = columns.clamp(max=5.0)
            left_farther = float(far[:half].mean() - far[half:].mean())  # column 0 is the left edge
            # a wall square ahead looks the same both ways: a robot turning already keeps its way
            self.turning = LEFT if (left_farther > 0.05 or (abs(left_farther) <= 0.05 and w >= 0)) else RIGHT
        return _turn(v, w, self.turning)


class EscapeTurn:
    """The bumper turn of a robot with a map (`explore`): on a press, a slow hard turn towards the way out, not a
    random one: the mean direction to the robot from the obstacle cells of its own map within `near` m and from the
    side the obstacle held it back on (`FrontierExplorer.touched`), so a corner's two walls turn it to face the
    room; it turns the shorter way until it faces there, and again on a press after that."""

    def __init__(self, explorer: "FrontierExplorer", near: float = 0.4) -> None:
        self.explorer, self.near, self.contacts, self.steps, self.action = explorer, near, None, 0, LEFT
        self.acting = False  # whether it drove this step (`MapGuard` leaves its turns alone)

    def _way_out(self, pose: np.ndarray, td: TensorDictBase) -> float:
        """The heading (rad) away from what the robot touches."""
        away = [pose[:2] - self.explorer.touched(pose, td)] if self.explorer.pose is not None else []
        obstacles = self.explorer.map.obstacles_near(pose[0], pose[1], self.near)
        away += list(pose[:2] - obstacles) if len(obstacles) else []
        if not away:
            return pose[2] + math.pi
        unit = np.array(away) / np.hypot(*np.array(away).T)[:, None]
        x, y = unit.mean(0)
        return math.atan2(y, x) if math.hypot(x, y) > 1e-6 else pose[2] + math.pi

    def __call__(self, td: TensorDictBase) -> int | None:
        contacts = int(td["contact_steps"])
        pressed = self.contacts is not None and contacts > self.contacts
        self.contacts = contacts
        if pressed and self.steps == 0:
            pose = td["pose"].double().numpy()
            error = wrap_angle(self._way_out(pose, td) - pose[2])
            self.action = LEFT if error >= 0 else RIGHT
            self.steps = int(math.ceil(abs(error) / (ACTIONS[LEFT] * DT)))
        self.acting = self.steps > 0
        if not self.acting:
            return None
        self.steps -= 1
        v, w = (float(x) for x in td["velocity"])
        return _turn(v, w, self.action)


class FrontierExplorer:
    """Frontier exploration (Yamauchi 1997) on the robot's own map (`OwnMap`: its perception's depth and dirt and
    its odometry, the env's exact `pose`), the memory a 4-frame network lacks: once its dirt view has shown no dirt
    for `patience` steps, or it has cleaned nothing for `stall` steps, it drives pure pursuit along the shortest
    seen-floor path to the nearest spot it saw and has not visited, else to the nearest floor it has not looked at,
    replanning every `replan` steps and after a press; it gives the wheels back as soon as dirt shows (and nothing
    stalls), when it arrives, or with nothing left to go to (then it starts its map over but for the floor: FCRNO2
    may miss a spot, or wall one in with an obstacle that is not there)."""

    def __init__(self, camera: tuple[int, int], patience: int = 10, stall: int = 60, replan: int = 10,
                 dirt_pixels: int = 10, lookahead: float = 0.5, arrive: float = 0.3) -> None:
        self.map, self.patience, self.stall, self.replan = OwnMap(camera), patience, stall, replan
        self.dirt_pixels, self.lookahead, self.arrive = dirt_pixels, lookahead, arrive
        self.quiet = self.idle = self.since_plan = 0
        self.left = self.contacts = self.pose = None
        self.path, self.goal = np.zeros((0, 2)), ""

    def _observe(self, td: TensorDictBase) -> tuple[np.ndarray, bool]:
        """Update the map and the counters; the pose, and whether the robot touched an obstacle on this step."""
        contacts, left = int(td["contact_steps"]), int(td["dirt_left"])
        pressed = self.contacts is not None and contacts > self.contacts
        cleaned = self.left is not None and left < self.left
        pose = td["pose"].double().numpy()
        touched = self.touched(pose, td) if pressed else None
        self.contacts, self.left, self.pose = contacts, left, pose
        self.map.update(pose, td["depth"], td.get("dirt", None), touched, cleaned)
        sees_dirt = int((td["dirt"] > 127).sum()) >= self.dirt_pixels if "dirt" in td.keys() else False
        self.quiet = 0 if sees_dirt else self.quiet + 1
        self.idle = 0 if cleaned else self.idle + 1
        return pose, pressed

    def touched(self, pose: np.ndarray, td: TensorDictBase) -> np.ndarray:
        """Where the robot touched: the way the step's (v, w) would have taken it and the obstacle did not let it
        (straight ahead when it could not tell), at its radius from its centre; `self.pose` is the step's start."""
        push = integrate(self.pose, *(float(x) for x in td["velocity"]))[:2] - pose[:2]
        if np.hypot(*push) < 1e-3:
            push = np.array([math.cos(pose[2]), math.sin(pose[2])])
        return pose[:2] + push / np.hypot(*push) * (ROBOT_RADIUS + 0.03)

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
        ahead = np.hypot(*(self.path - pose[:2]).T)
        near = int(ahead.argmin())
        beyond = np.flatnonzero(ahead[near:] >= self.lookahead)
        carrot = self.path[near + int(beyond[0])] if len(beyond) else self.path[-1]
        heading = math.atan2(carrot[1] - pose[1], carrot[0] - pose[0])
        v, w = (float(x) for x in td["velocity"])
        return pursue(v, w, wrap_angle(heading - pose[2]))


class MapGuard:
    """The last say on every action, from the robot's own map (the `FrontierExplorer`'s, which updates it): where
    `action` followed by the best next one, each held, would bring the robot within `reach` m of an obstacle cell's
    centre in `horizon` steps, the first action of the pair that stays clear longest instead (on a tie, `action`);
    where its first step already ends within reach, or while `escape` turns, `action` (getting out is
    `EscapeTurn`'s part).
    The map remembers the obstacles beside and behind the robot, which its camera no longer sees; the base cannot
    stop (v >= 0.2 m/s), so a pair of actions can slow down and then turn."""

    def __init__(self, own_map: OwnMap, escape: EscapeTurn | None = None, horizon: int = 8,
                 reach: float = ROBOT_RADIUS + 0.07) -> None:
        self.map, self.escape, self.horizon, self.reach = own_map, escape, horizon, reach

    def __call__(self, td: TensorDictBase) -> None:
        return None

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


REFLEXES = {
    "none": "its network alone",
    "turn": "on a bumper press, a random turn away (BumperTurn)",
    "walk": "turn, and a straight walk after 150 steps without dirt (Wander)",
    "shield": "turn, then a turn from what its depth shows close ahead (DepthShield), then walk",
    "explore": ("a map of its own from its depth and dirt views: on a press it turns to face the way out "
                "(EscapeTurn), when no dirt shows it drives to the nearest remembered spot or unexplored floor "
                "(FrontierExplorer), and its map vetoes any action that runs into an obstacle (MapGuard)"),
}
"""What a trained robot may do besides its network, all scripted (not learned), by name, in words."""


def make_reflexes(reflex: str, rng: np.random.Generator, camera: tuple[int, int]) -> list:
    """The reflexes of `reflex` (one of `REFLEXES`) in the order they take the wheels; `camera` (H, W)."""
    turn, walk = [BumperTurn(rng)], [Wander()]
    return {"none": [], "turn": turn, "walk": turn + walk, "shield": turn + [DepthShield(camera)] + walk,
            "explore": _explorer(camera)}[reflex]


def _explorer(camera: tuple[int, int]) -> list:
    explorer = FrontierExplorer(camera)
    escape = EscapeTurn(explorer)
    return [escape, explorer, MapGuard(explorer.map, escape)]
