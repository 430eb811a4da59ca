"""Reproduce the paper: dataset, FCRNO2, Table I configurations #2-#8, and Table II in the test world."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.pipeline import (
    check_stages,
    ensure_d3qn,
    ensure_dataset,
    ensure_fcrno2,
    evaluate_and_report,
    stage_config,
)


@hydra.main(config_path="config", config_name="reproduce_paper", version_base=None)
def main(cfg: DictConfig) -> None:
    check_stages(cfg, "recipes/config/reproduce_paper.yaml (with its overrides)", list(cfg.experiments))
    out = Path(cfg.out)
    data = ensure_dataset(cfg.dataset, out / "data")
    fcrno2, _ = ensure_fcrno2(cfg.fcrno2, data=str(data), out=str(out / "fcrno2"))
    policies = {"random": "random"}
    for name in cfg.experiments:
        policies[name] = str(
            ensure_d3qn(cfg.d3qn, experiment=name, out=str(out / name), **{"perception.checkpoint": str(fcrno2)})
        )
    fcrn, d3qn, evaluation = (
        stage_config(r, cfg[k])
        for r, k in (("train_fcrno2", "fcrno2"), ("train_d3qn", "d3qn"), ("evaluate", "evaluate"))
    )
    notes = (
        f"Table I configurations trained for {d3qn.episodes} episodes on FCRNO2 `{fcrn.fcrn.preset}` "
        f"L={fcrn.fcrn.L}; {evaluation.runs} test runs each, capped at {evaluation.max_steps} steps."
    )
    report = evaluate_and_report(
        cfg.evaluate, policies, out / "evaluation", "CleanNav: the paper's Table II in pybullet", notes, with_paper=True
    )
    print(f"report: {report}")


if __name__ == "__main__":
    main()
