"""Steps per second of `CleaningEnv.rollout` against a bare pybullet loop doing the same work.

The env runs random-action rollouts of 500 steps (a training episode's cap); the bare loop then
replays exactly those actions from the same start poses with no TorchRL in between: the same
pose integration, collision queries and 160 x 128 renders of the same views. Both run in this
process, alternately, and the ratio is the figure to watch (target: the env at >= 90 % of the
bare loop).

    python bench/env_speed.py [--steps 2000] [--world test] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from envs import Camera, CleaningEnv, Rules
from envs.robot import INITIAL_VELOCITY, apply_action, integrate


def env_rollouts(env: CleaningEnv, steps: int, seed: int, length: int = 500) -> tuple[float, list]:
    """Steps per second of `env.rollout`, and each rollout's (start pose, actions) for the replay."""
    torch.manual_seed(seed)
    env.set_seed(seed)
    records, elapsed = [], 0.0
    for done in range(0, steps, length):
        began = time.perf_counter()
        rollout = env.rollout(min(length, steps - done), break_when_any_done=False)
        elapsed += time.perf_counter() - began
        records.append((rollout["pose"][0].double().numpy(), rollout["action"].tolist()))
    return steps / elapsed, records


def bare_loop(env: CleaningEnv, records: list) -> float:
    """Steps per second of pose integration + collision query + render over the same actions."""
    scene, steps = env.scene, sum(len(actions) for _, actions in records)
    began = time.perf_counter()
    for start, actions in records:
        pose, (v, w) = start, INITIAL_VELOCITY
        for action in actions:
            v, w = apply_action(action, v, w)
            new = integrate(pose, v, w)
            pose = np.array([pose[0], pose[1], new[2]]) if scene.collides(new[0], new[1]) else new
            scene.render(pose, depth=False)
    return steps / (time.perf_counter() - began)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--world", default="test")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    env = CleaningEnv(args.world, Camera(160, 128), Rules(mode="eval"))
    env_rollouts(env, 100, 0)
    bare, ours = [], []
    for k in range(args.repeats):
        rate, records = env_rollouts(env, args.steps, k)
        ours.append(rate)
        bare.append(bare_loop(env, records))
    env.close()
    b, o = float(np.median(bare)), float(np.median(ours))
    ratio = float(np.median(np.array(ours) / np.array(bare)))
    print(f"bare pybullet loop : {b:8.1f} steps/s  (median of {args.repeats} x {args.steps} steps, 160 x 128 RGB)")
    print(f"CleaningEnv.rollout: {o:8.1f} steps/s")
    print(f"ratio env / bare   : {ratio:8.3f}  (median of per-repeat ratios; target >= 0.90)")


if __name__ == "__main__":
    main()
