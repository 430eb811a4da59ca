"""A random robot (the paper's configuration #1) for one evaluation episode; writes its route map."""

from __future__ import annotations

import time
from pathlib import Path

import hydra
import torch
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.evaluation.config import RANDOM_EPISODE_SOURCE
from cleannav.report.route_map import route_from_rollout, save_route_map
from envs import Camera, CleaningEnv, Rules


@hydra.main(config_path="config", config_name="random_episode", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, RANDOM_EPISODE_SOURCE)
    torch.manual_seed(cfg.seed)
    env = CleaningEnv(cfg.world, Camera(rgb=False), Rules(mode="eval", max_steps=cfg.max_steps), seed=cfg.seed)
    began = time.perf_counter()
    rollout = env.rollout(cfg.max_steps)
    wall = time.perf_counter() - began
    last = rollout[-1]["next"]
    total = len(env.world.dirt)
    poses, bumps = route_from_rollout(rollout)
    picture = save_route_map(
        Path(cfg.out) / "route_random.png",
        env.world,
        poses,
        bumps,
        title=f"random, {env.world.name}: {len(rollout)} steps, {len(bumps)} bumps",
    )
    env.close()
    print(
        f"world {env.world.name}: {len(rollout)} steps ({len(rollout) * 0.2:.0f} s simulated, {wall:.1f} s wall), "
        f"{int(last['bumps'])} bumps, dirt visited {total - int(last['dirt_left'])}/{total}, "
        f"finished: {bool(last['terminated'])}"
    )
    print(f"route map: {picture}")


if __name__ == "__main__":
    main()
