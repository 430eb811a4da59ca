"""Where an evaluation run step goes: one run of a policy row under cProfile, its time split into FCRNO2, the
Q-network, the scripted stack's own map, plans and guard, the env's step (physics, render, observation) and the rest
(TorchRL's transforms, tensordict, the measures), in ms a step and as shares, at one torch thread (a pool worker's
share of this 2-core machine). cProfile slows Python-heavy parts more than the convolutions: read the shares.

    python bench/step_profile.py [--policy "pretrained/generalist.pt reflex=explore"] [--room 0] [--steps 400]
"""

from __future__ import annotations

import argparse
import cProfile
import inspect
import pstats
import time

import torch

from cleannav.evaluation.protocol import Job, Runner, StuckRule
from cleannav.evaluation.rows import parse_spec
from cleannav.evaluation.suite import UnseenSuite
from cleannav.navigation.guard import MapGuard
from cleannav.navigation.own_map import OwnMap
from cleannav.perception import infer
from envs.cleaning_env import CleaningEnv
from modules.d3qn import D3QNI2

PARTS = {
    "FCRNO2": infer,
    "Q-network": D3QNI2.forward,
    "own map update": OwnMap.update,
    "own map plans": OwnMap.plan,
    "map guard": MapGuard.veto,
    "env step": CleaningEnv._step,
}
"""Each part by the function whose cumulative time it is (none calls another of them)."""


def _key(function) -> tuple[str, int, str]:
    return inspect.getsourcefile(function), inspect.getsourcelines(function)[1], function.__name__


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="pretrained/generalist.pt reflex=explore")
    parser.add_argument("--room", type=int, default=0, help="the unseen suite's room (0: seed 1,000,000)")
    parser.add_argument("--steps", type=int, default=400, help="the run's step cap")
    parser.add_argument("--contact", default="slide")
    args = parser.parse_args()
    torch.set_num_threads(1)
    spec, pins = parse_spec(args.policy, 0)
    world = UnseenSuite(with_test=False).worlds()[args.room]
    settings = dict(stuck=StuckRule(), reflex=pins.get("reflex", "none"), contact=args.contact)
    runner = Runner()
    runner(Job(spec, world, 5, (0,), **settings))  # loads the policy and builds its env outside the profile
    profile = cProfile.Profile()
    began = time.perf_counter()
    profile.enable()
    run = runner(Job(spec, world, args.steps, (0,), **settings))[0]
    profile.disable()
    wall, steps = time.perf_counter() - began, run["steps"]
    runner.close()
    stats = pstats.Stats(profile).stats
    parts = {name: stats.get(_key(function), (0, 0, 0, 0.0))[3] for name, function in PARTS.items()}
    total = sum(v[2] for v in stats.values())  # every function's own time: the profiled run's whole time
    parts["the rest"] = total - sum(parts.values())
    print(f"{args.policy} in {world.name}: {steps} steps, {wall / steps * 1000:.1f} ms a step under the profiler")
    for name, seconds in parts.items():
        print(f"  {name:16s} {seconds / steps * 1000:6.1f} ms  {seconds / total:5.1%}")


if __name__ == "__main__":
    main()
