"""Gather a sweep's training runs (a hydra multirun's folder) per configuration, seeds pooled: reward curves with
a band over seeds, and Table II's columns as mean +- std over seeds and runs (JSON, Markdown, PNG)."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.evaluation.aggregate import aggregate_sweep, aggregate_table
from cleannav.evaluation.config import AGGREGATE_SOURCE
from cleannav.evaluation.protocol import Protocol
from envs import load_world


@hydra.main(config_path="config", config_name="aggregate", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, AGGREGATE_SOURCE)
    out = Path(cfg.out) if cfg.out else Path(cfg.sweep) / "aggregate"
    world, protocol = load_world(cfg.world), Protocol.from_config(cfg)
    stats = aggregate_sweep(Path(cfg.sweep), world, protocol, out, cfg.window, cfg.allow_missing)
    print(aggregate_table(stats))
    print(f"written: {out / 'aggregate.json'}, {out / 'aggregate.md'}, {out / 'rewards.png'}")


if __name__ == "__main__":
    main()
