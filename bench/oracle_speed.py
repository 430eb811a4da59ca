"""The oracle's planning at the world format's maxima: a 30 m room, 100 obstacles, 500 dirt spots. Prints the
seconds from its reset to its first action (the distance matrix, the tour) and of one replan (a path to a spot).

    python bench/oracle_speed.py [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cleannav.evaluation.policies import OraclePolicy
from envs import Camera, CleaningEnv, Rules, parse_world
from envs.world import MAX_DIRT, MAX_OBSTACLES, MAX_ROOM_SIZE


def largest_world(seed: int):
    """A room of the largest size with the most obstacles (a 10 x 10 grid of posts) and the most spots."""
    rng = np.random.default_rng(seed)
    half = MAX_ROOM_SIZE / 2
    posts = np.linspace(-half + 2.0, half - 2.0, int(np.sqrt(MAX_OBSTACLES)))
    obstacles = [{"shape": "cylinder", "x": float(x), "y": float(y), "radius": 0.3} for x in posts for y in posts]
    tiles = [(-half + 0.25 + 0.5 * c, -half + 0.25 + 0.5 * r) for c in range(60) for r in range(60)]
    free = [t for t in tiles if min(np.hypot(t[0] - x, t[1] - y) for x in posts for y in posts) > 0.6]
    dirt = [list(free[i]) for i in sorted(rng.choice(len(free), MAX_DIRT, replace=False))]
    start = {"x": 0.25 + posts[0] + 1.0, "y": 0.25 + posts[0] + 1.0, "yaw": 0.0}
    raw = {"name": "largest", "size": MAX_ROOM_SIZE, "tile": 0.5, "start": start, "obstacles": obstacles, "dirt": dirt}
    return parse_world(raw, source="largest")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    world = largest_world(args.seed)
    env = CleaningEnv(world, Camera(rgb=False), Rules(mode="eval", max_steps=10))
    oracle = OraclePolicy()
    td = env.reset()
    began = time.perf_counter()
    oracle.reset(0, env)
    oracle(td)
    first = time.perf_counter() - began
    began = time.perf_counter()
    oracle._replan(td["pose"].double().numpy())
    replan = time.perf_counter() - began
    print(f"{world.size:.0f} m, {len(world.obstacles)} obstacles, {len(world.dirt)} spots")
    print(f"reset to first action: {first:.1f} s; one replan: {replan:.2f} s")


if __name__ == "__main__":
    main()
