"""The simulated world and robot: world files, layouts, rewards and the TorchRL `CleaningEnv`."""

from envs.cleaning_env import CleaningEnv
from envs.layouts import LayoutSchedule, random_dirt_layout
from envs.reward import REWARDS, DirtReward, DriveReward, make_reward
from envs.world import ROBOT_RADIUS, VISIT_RADIUS, World, WorldError, load_world, parse_world

__all__ = [
    "CleaningEnv",
    "LayoutSchedule",
    "random_dirt_layout",
    "VISIT_RADIUS",
    "REWARDS",
    "DirtReward",
    "DriveReward",
    "make_reward",
    "ROBOT_RADIUS",
    "World",
    "WorldError",
    "load_world",
    "parse_world",
]
