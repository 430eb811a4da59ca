"""Evaluate policies in a world by the paper's protocol; writes results.json, table.md, route maps
and the coverage figure under `out`."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.evaluation.config import SOURCE
from cleannav.evaluation.protocol import StuckRule, Variants, evaluate, log_results, run_caption, run_pool
from cleannav.evaluation.suite import UnseenSuite, evaluate_suite, suite_worlds, summary_table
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

    stuck = StuckRule(cfg.stuck_steps, cfg.stuck_distance)
    variants = Variants(tuple(cfg.epsilons), tuple(cfg.reflexes), tuple(cfg.perceptions))
    if cfg.suite:
        worlds = suite_worlds(cfg.suite, UnseenSuite(**cfg.unseen))
        with run_pool(cfg.workers) as pool:
            summary = evaluate_suite(
                worlds,
                policies,
                cfg.runs,
                out,
                cfg.max_steps,
                cfg.seed,
                stuck,
                variants,
                cfg.progress_bars,
                progress,
                pool,
                cfg.contact,
            )
        print(summary_table(summary))
        print(f"written: {out / 'summary.json'}, {out / 'rooms.json'}, {out}/route_maps_*.png, {out / 'rooms'}/")
        return
    with run_pool(cfg.workers) as pool:
        results = evaluate(
            load_world(cfg.world),
            policies,
            cfg.runs,
            out,
            cfg.max_steps,
            cfg.seed,
            progress,
            stuck,
            variants,
            cfg.progress_bars,
            pool=pool,
            contact=cfg.contact,
        )
    log_results(
        make_logger(cfg.logger.backend, out, cfg.logger.name, cfg.logger.project, cfg.logger.mode), results, out
    )
    print(table(results))
    print(f"written: {out / 'results.json'}, {out / 'table.md'}, {out / 'coverage.png'}, {out / 'routes'}/")


if __name__ == "__main__":
    main()
