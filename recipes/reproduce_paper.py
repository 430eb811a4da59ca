"""Reproduce the paper: dataset, FCRNO2, Table I configurations #2-#8, and Table II in the test world."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.pipeline import ensure_d3qn, ensure_dataset, ensure_fcrno2, evaluate_and_report


@hydra.main(config_path="config", config_name="reproduce_paper", version_base=None)
def main(cfg: DictConfig) -> None:
    out = Path(cfg.out)
    data = ensure_dataset(cfg.dataset, out / "data")
    fcrno2, _ = ensure_fcrno2(cfg.fcrno2, data=str(data), out=str(out / "fcrno2"))
    policies = {"random": "random"}
    for name in cfg.experiments:
        policies[name] = str(ensure_d3qn(cfg.d3qn, experiment=name, fcrno2_checkpoint=str(fcrno2),
                                         out=str(out / name)))
    notes = (f"Table I configurations trained for {cfg.d3qn.episodes} episodes on FCRNO2 `{cfg.fcrno2.model.preset}` "
             f"L={cfg.fcrno2.model.L}; {cfg.evaluate.runs} test runs each, capped at {cfg.evaluate.max_steps} steps.")
    report = evaluate_and_report(cfg.evaluate.world, policies, cfg.evaluate.runs, cfg.evaluate.max_steps,
                                 out / "evaluation", "CleanNav: the paper's Table II in pybullet", notes,
                                 with_paper=True)
    print(f"report: {report}")


if __name__ == "__main__":
    main()
