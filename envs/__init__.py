"""The simulated world and robot: world files, layouts, rewards and the TorchRL `CleaningEnv`."""

from envs.cleaning_env import Camera, CleaningEnv, Rules
from envs.layouts import LayoutSchedule, random_dirt_layout
from envs.reward import REWARDS, DirtReward, DriveReward, StepRecord, make_reward
from envs.world import ROBOT_RADIUS, VISIT_RADIUS, World, WorldError, load_world, parse_world

__all__ = [
    "Camera",
    "CleaningEnv",
    "Rules",
    "LayoutSchedule",
    "random_dirt_layout",
    "VISIT_RADIUS",
    "REWARDS",
    "DirtReward",
    "DriveReward",
    "StepRecord",
    "make_reward",
    "ROBOT_RADIUS",
    "World",
    "WorldError",
    "load_world",
    "parse_world",
]
