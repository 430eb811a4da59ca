"""D3QNI2 training speed: env steps per second of configuration #2 with the `cpu` FCRNO2, and the
share of each part of a step (render + env, FCRNO2, Q-network act, gradient step).

The parts are timed in this process on the same inputs; the whole loop is then run for `--frames`
frames through `train_d3qn`, and the projected time of 800 episodes is given for the mean
episode length you pass (the paper's episodes end on a bump or after 500 steps).

    python bench/train_speed.py --fcrno2 runs/fcrno2_cpu_L2/checkpoint.pt [--frames 300] [--mean-length 150] \
        [collector.frames_per_batch=4 optim.batch_size=32 ...]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from cleannav.d3qn.factories import make_env, make_loss, make_model, make_replay, replay_keys
from cleannav.d3qn.training import gradient_step, train_d3qn
from cleannav.perception import load_perception_model

CONFIG_DIR = str(Path(__file__).resolve().parents[1] / "recipes" / "config")


def timed(fn, repeats: int) -> float:
    fn()
    began = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - began) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fcrno2", required=True, help="an FCRNO2 checkpoint (the cpu preset)")
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--mean-length", type=float, default=150.0, help="mean episode length for the projection")
    parser.add_argument("overrides", nargs="*", help="train_d3qn overrides, e.g. collector.frames_per_batch=4")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp, initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose("train_d3qn", overrides=["experiment=table1_2", f"perception.checkpoint={args.fcrno2}",
                                               f"out={tmp}", "logger.backend=none", "eval.every=0",
                                               "checkpoint.every=100000", "device=cpu", *args.overrides])
        OmegaConf.set_struct(cfg, False)
        cfg.device_resolved = "cpu"
        fcrno2 = load_perception_model(cfg.perception, "cpu")
        env = make_env(cfg, fcrno2)
        actor = make_model(cfg, env)
        td = env.reset()
        actor(td)
        loss_module, target = make_loss(cfg, actor, env)
        optimizer = torch.optim.Adam(loss_module.parameters(), lr=1e-4, fused=True)
        replay = make_replay(cfg, Path(tmp))
        replay.extend(env.rollout(64, actor, break_when_any_done=False).select(*replay_keys(cfg)))
        base = env.base_env

        def render() -> None:
            base.scene.render(base._ep.pose, depth=False)

        def perceive() -> None:
            env.transform[0]._call(td.clone())

        def act() -> None:
            with torch.no_grad():
                actor(td.clone())

        def update() -> None:
            gradient_step(replay, loss_module, optimizer, target, torch.device("cpu"))

        parts = {"render": timed(render, args.repeats), "FCRNO2": timed(perceive, args.repeats),
                 "Q-network act": timed(act, args.repeats), "gradient step": timed(update, args.repeats)}
        env.close()
        cfg.episodes, cfg.random_episodes, cfg.max_frames = 10 ** 9, 0, args.frames
        began = time.perf_counter()
        frames = train_d3qn(cfg)["frames"]
        rate = frames / (time.perf_counter() - began)
    parts["gradient step"] *= cfg.optim.updates_per_batch / cfg.collector.frames_per_batch
    total = sum(parts.values())
    print(f"parts of one env step (ms; the gradient step spread over its {cfg.collector.frames_per_batch} frames; "
          f"sum {total * 1e3:.1f} ms):")
    for name, seconds in parts.items():
        print(f"  {name:14s} {seconds * 1e3:7.2f} ms  {seconds / total:6.1%}")
    print(f"training loop: {rate:.1f} env steps/s over {frames} frames (configuration #2, cpu FCRNO2, batch "
          f"{cfg.optim.batch_size}, {cfg.optim.updates_per_batch} update per {cfg.collector.frames_per_batch} frame)")
    minutes = 800 * args.mean_length / rate / 60
    print(f"projected 800 episodes at {args.mean_length:.0f} steps each: {minutes:.0f} min (target <= 60 min)")


if __name__ == "__main__":
    main()
