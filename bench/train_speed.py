"""D3QNI2 training speed of configuration #2 (cpu FCRNO2, one update of 32 per 16 frames): the recipe's
loop against the one-env eager loop it replaced, both run here through `train_d3qn` on the same settings.

Baseline: 1 env, fp32 FCRNO2, both stacks stored per transition. Fast: `collector.workers` env processes,
FCRNO2 once a step for all of them in bf16, single-frame replay (what train_d3qn.yaml now sets). Without
`--fcrno2` an FCRNO2 with random weights is used (it costs the same). The parts of a step are timed in
this process on the same inputs (the render of one env; FCRNO2 and the Q-network per frame at the batch
of the workers; the gradient step spread over its 16 frames) and given as shares.

    python bench/train_speed.py [--frames 1200] [--workers 8] [--async] [--ray] [--json] [overrides for both runs ...]

`--async` also runs the fast loop with its collector in a process of its own (`collector.backend=async`: it
collects the next batch while this process learns). `--ray` also runs the fast loop with its workers as Ray remote
collectors (`collector.backend=ray`, a local Ray of this machine's cores; the distributed extra), each with its own
perception chain, beside the local workers.
"""

from __future__ import annotations

import argparse
import json
import logging
import tempfile
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import cleannav.d3qn.config  # noqa: F401  (registers the schemas)
from cleannav.checkpoints import save_checkpoint
from cleannav.d3qn.factories import (
    env_from_config,
    make_loss,
    make_model,
    model_image_size,
    replay_from_config,
    replay_keys,
    store,
)
from cleannav.d3qn.training import gradient_step, train_d3qn
from cleannav.fcrno2.network import model_config_dict, resolve_precision
from cleannav.perception import load_perception_model
from modules.fcrn import make_fcrn

CONFIG_DIR = str(Path(__file__).resolve().parents[1] / "recipes" / "config")
FRAMES_800 = 149_824
"""Env steps of the last full 800-episode configuration #2 run (README), for the projection."""
BASELINE = ["collector.workers=1", "perception.precision=fp32", "replay.store=stacks"]


def timed(fn, repeats: int) -> float:
    fn()
    began = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - began) / repeats


def parts_ms(cfg, repeats: int) -> dict[str, float]:
    """ms per env step of each part, in this process, for the config's workers and settings."""
    workers = cfg.collector.workers
    fcrno2 = load_perception_model(cfg.perception, "cpu")
    env = env_from_config(cfg, fcrno2, workers=workers)
    try:
        actor = make_model(env, cfg.model.views, cfg.model.head, model_image_size(cfg, fcrno2))
        td = env.reset()
        actor(td)
        loss_module, target = make_loss(actor, env, cfg.gamma, cfg.loss.function, cfg.target)
        optimizer = torch.optim.Adam(loss_module.parameters(), lr=1e-4, fused=True)
        with tempfile.TemporaryDirectory() as tmp:
            replay = replay_from_config(cfg, Path(tmp))
            for _ in range(4):
                store(
                    replay, env.rollout(64 // workers, actor, break_when_any_done=False), replay_keys(cfg.model.views)
                )
            render = env_from_config(cfg, fcrno2).base_env
            render.reset()
            perception = env.transform[0]
            result = {
                "render": timed(lambda: render.scene.render(render._ep.pose, depth=False), repeats),
                "FCRNO2": timed(lambda: perception._call(td.clone()), repeats) / workers,
                "Q-network act": timed(lambda: actor(td.clone()), repeats) / workers,
                "gradient step": timed(
                    lambda: gradient_step(replay, loss_module, optimizer, target, torch.device("cpu")), repeats
                )
                * cfg.optim.updates_per_batch
                / cfg.collector.frames_per_batch,
            }
            render.close()
    finally:
        env.close()
    return {name: seconds * 1e3 for name, seconds in result.items()}


def steps_per_second(cfg, frames: int) -> float:
    cfg.episodes, cfg.random_episodes, cfg.max_frames = 10**9, 0, frames
    result = train_d3qn(cfg)
    return result["frames"] / result["wall_seconds"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fcrno2", help="an FCRNO2 checkpoint (default: random weights, the cpu preset)")
    parser.add_argument("--frames", type=int, default=1200)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument(
        "--workers", type=int, default=None, help="collector.workers of the fast run (default: the recipe's)"
    )
    parser.add_argument(
        "--async",
        dest="async_",
        action="store_true",
        help="also time the fast loop with its collector in its own process",
    )
    parser.add_argument("--ray", action="store_true", help="also time the fast loop on Ray remote collectors")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("overrides", nargs="*", help="train_d3qn overrides for both runs")
    args = parser.parse_args()
    if args.json:  # stdout holds the JSON object alone (torchrl logs its storages' start-up there)
        logging.getLogger("torchrl").setLevel(logging.WARNING)
    with tempfile.TemporaryDirectory() as tmp, initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        checkpoint = args.fcrno2 or str(
            save_checkpoint(
                Path(tmp) / "fcrno2.pt",
                {
                    "kind": "fcrno2",
                    "model_config": model_config_dict(make_fcrn("cpu", L=2)),
                    "model": make_fcrn("cpu", L=2).state_dict(),
                },
            )
        )

        def config(name: str, *extra: str):
            cfg = compose(
                "train_d3qn",
                overrides=[
                    "experiment=table1_2",
                    f"perception.checkpoint={checkpoint}",
                    f"out={tmp}/{name}",
                    "logger.backend=none",
                    "eval.every=0",
                    "checkpoint.every=100000",
                    "device=cpu",
                    "collector.frames_per_batch=16",
                    "optim.batch_size=32",
                    *args.overrides,
                    *extra,
                ],
            )
            OmegaConf.set_struct(cfg, False)
            cfg.device_resolved = "cpu"
            return cfg

        workers = [f"collector.workers={args.workers}"] if args.workers else []
        fast = config("fast", *workers)
        baseline = config("baseline", *BASELINE)
        rates = {"baseline": steps_per_second(baseline, args.frames), "fast": steps_per_second(fast, args.frames)}
        for name, asked in (("async", args.async_), ("ray", args.ray)):
            if asked:
                rates[name] = steps_per_second(config(name, *workers, f"collector.backend={name}"), args.frames)
        parts = {
            "baseline": parts_ms(config("parts_baseline", *BASELINE), args.repeats),
            "fast": parts_ms(config("parts_fast", *workers), args.repeats),
        }
    result = {
        "steps_per_second": rates["fast"],
        "baseline_steps_per_second": rates["baseline"],
        "ratio": rates["fast"] / rates["baseline"],
        "projected_minutes_800": FRAMES_800 / rates["fast"] / 60,
        "baseline_projected_minutes_800": FRAMES_800 / rates["baseline"] / 60,
        "frames": args.frames,
        "workers": fast.collector.workers,
        "threads": torch.get_num_threads(),
        "precision": resolve_precision(fast.perception.precision, "cpu"),
        **{f"{name}_steps_per_second": rates[name] for name in ("async", "ray") if name in rates},
        **{f"{name}_ratio": rates[name] / rates["baseline"] for name in ("async", "ray") if name in rates},
        "parts_ms": parts,
        "shares": {run: {k: v / sum(p.values()) for k, v in p.items()} for run, p in parts.items()},
    }
    if args.json:
        print(json.dumps(result))
        return
    for run in ("baseline", "fast"):
        print(
            f"{run}: parts of one env step (ms):",
            ", ".join(f"{k} {v:.2f} ({result['shares'][run][k]:.0%})" for k, v in parts[run].items()),
        )
    print(
        f"training loop over {args.frames} frames: {rates['fast']:.1f} env steps/s with {result['workers']} workers "
        f"against {rates['baseline']:.1f} for the one-env eager loop (ratio {result['ratio']:.2f}, target >= 2.5); "
        f"800 episodes ({FRAMES_800:,} frames) projected {result['projected_minutes_800']:.0f} min "
        f"(baseline {result['baseline_projected_minutes_800']:.0f} min)"
    )
    for name, where in (("async", "its collector in a process of its own"), ("ray", "Ray remote collectors")):
        if name in rates:
            print(
                f"the same loop with {where}: {rates[name]:.1f} env steps/s (ratio {result[name + '_ratio']:.2f}, "
                f"{rates[name] / rates['fast']:.2f} of the local loop's rate)"
            )


if __name__ == "__main__":
    main()
