"""The scripted reflexes, each an `ActionSource` (`cleannav.navigation.contract`): `BumperTurn` (on a bumper press,
a random turn), `Wander` (a straight walk after a while without dirt), `DepthShield` (a turn away from what the robot's
own depth image shows close ahead) and `EscapeTurn` (on a press, a turn towards the way out on the robot's own map).
A cheap cleaning robot's firmware, not learned; `FrontierExplorer` and `MapGuard` have modules of their own."""

from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDictBase

from cleannav.navigation.explorer import FrontierExplorer
from cleannav.navigation.motion import hard_turn, straight_on, wrap_angle
from cleannav.navigation.own_map import camera_rays
from cleannav.perception import BYTE_SCALES, DEPTH_SCALE_M
from envs.robot import ACTIONS, DT, LEFT, RIGHT
from envs.scene import CAMERA_HEIGHT
from envs.world import ROBOT_RADIUS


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
            out[i] = hard_turn(*(float(x) for x in velocity[i]), int(self.turn_action[i]))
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
        return straight_on(float(td["velocity"][1]))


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

    def __init__(
        self,
        camera: tuple[int, int],
        stop: float = 0.75,
        clear: float = 1.0,
        margin: float = 0.05,
        rise: float = 0.06,
        min_pixels: int = 40,
    ) -> None:
        self.camera, self.stop, self.clear, self.margin = camera, stop, clear, margin
        self.rise, self.min_pixels, self.turning, self._grid = rise, min_pixels, None, None

    def _rays(self, h: int, w: int) -> tuple[torch.Tensor, torch.Tensor]:
        if self._grid is None or self._grid[0].shape != (h, w):
            self._grid = camera_rays(h, w, self.camera)
        return self._grid

    def obstacle_range(self, depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(z of each obstacle pixel ahead, inf elsewhere; each column's nearest obstacle z) from a uint8 frame."""
        # bytes / 85 * 5 in that order: * DEPTH_M_PER_BYTE rounds differently, and the shield was tuned on this one
        z = depth.reshape(depth.shape[-2:]).float() / BYTE_SCALES["depth"] * DEPTH_SCALE_M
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
        return hard_turn(v, w, self.turning)


class EscapeTurn:
    """The bumper turn of a robot with a map (`explore`): on a press, a slow hard turn towards the way out, not a
    random one: the mean direction to the robot from the obstacle cells of its own map within `near` m and from the
    side the obstacle held it back on (`FrontierExplorer.touched`), so a corner's two walls turn it to face the
    room; it turns the shorter way until it faces there, and again on a press after that."""

    def __init__(self, explorer: FrontierExplorer, near: float = 0.4) -> None:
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
        return hard_turn(v, w, self.action)
