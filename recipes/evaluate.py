"""Evaluate policies in a world by the paper's protocol; writes results.json, table.md, route maps
and the coverage figure under `out`."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.evaluation.config import SOURCE
from cleannav.evaluation.protocol import Protocol, Variants, evaluate, log_results, run_caption, run_pool
from cleannav.evaluation.suite import ApartmentSuite, UnseenSuite, evaluate_suite, suite_worlds, summary_table
from cleannav.loggers import make_logger
from cleannav.report.tables import table
from envs import load_world


@hydra.main(config_path="config", config_name="evaluate", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, SOURCE)
    # `policies=random` (no brackets) is one policy, not the letters of its name
    policies = [cfg.policies] if isinstance(cfg.policies, str) else list(cfg.policies)
    out = Path(cfg.out)

    def progress(name: str, k: int, row: dict) -> None:
        print(
            f"{name} run {k + 1}: {run_caption(row)} ({row['contact_steps']} contact steps), "
            f"dirt {row['dirt_visited']}/{row['dirt_total']}, {row['wall_seconds']:.1f} s",
            flush=True,
        )

    protocol, variants = Protocol.from_config(cfg), Variants.from_config(cfg)
    if cfg.suite:
        worlds = suite_worlds(cfg.suite, UnseenSuite(**cfg.unseen), ApartmentSuite(**cfg.apartments))
        with run_pool(cfg.workers) as pool:
            summary = evaluate_suite(
                worlds, policies, out, protocol, variants, bars=cfg.progress_bars, progress=progress, pool=pool
            )
        print(summary_table(summary))
        print(f"written: {out / 'summary.json'}, {out / 'rooms.json'}, {out}/route_maps_*.png, {out / 'rooms'}/")
        return
    with run_pool(cfg.workers) as pool:
        results = evaluate(
            load_world(cfg.world),
            policies,
            out,
            protocol,
            variants,
            progress=progress,
            bars=cfg.progress_bars,
            pool=pool,
        )
    log_results(
        make_logger(cfg.logger.backend, out, cfg.logger.name, cfg.logger.project, cfg.logger.mode), results, out
    )
    print(table(results))
    print(f"written: {out / 'results.json'}, {out / 'table.md'}, {out / 'coverage.png'}, {out / 'routes'}/")


if __name__ == "__main__":
    main()
