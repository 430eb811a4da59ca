"""The main job (`make demo`): collect, train FCRNO2, train D3QNI2, evaluate, and write report.md."""

from __future__ import annotations

import time
from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.pipeline import check_stages, ensure_d3qn, ensure_dataset, ensure_fcrno2, evaluate_and_report, stage_config


@hydra.main(config_path="config", config_name="demo", version_base=None)
def main(cfg: DictConfig) -> None:
    check_stages(cfg, "recipes/config/demo.yaml (with its overrides)")
    out, began = Path(cfg.out), time.perf_counter()
    data = ensure_dataset(cfg.dataset, out / "data")
    fcrno2, metrics = ensure_fcrno2(cfg.fcrno2, data=str(data), out=str(out / "fcrno2"))
    policy = ensure_d3qn(cfg.d3qn, **{"perception.checkpoint": str(fcrno2)}, out=str(out / "d3qn"))
    test, d3qn, evaluation = metrics["test"], stage_config("train_d3qn", cfg.d3qn), stage_config("evaluate", cfg.evaluate)
    notes = (f"A short run: {stage_config('collect_dataset', cfg.dataset).frames} frames, FCRNO2 `cpu` for "
             f"{metrics['epochs']} epochs (test depth delta<1.25 {test['depth/delta1']:.3f}, dirt spot recall "
             f"{test['dirt/spot_recall']:.3f} at {test['dirt/spot_fp_rate']:.3f} false positives), D3QNI2 "
             f"configuration #2 for {d3qn.episodes} episodes, each test run capped at {evaluation.max_steps} steps. "
             f"It shows the pipeline working end to end, not a trained robot: see the README for the full-length runs.")
    report = evaluate_and_report(cfg.evaluate, {"cleannav_demo": str(policy), "random": "random",
                                                "bump_turn": "bump_turn", "oracle": "oracle"},
                                 out / "evaluation", "CleanNav demo", notes)
    print(f"report: {report}  (whole demo {(time.perf_counter() - began) / 60:.1f} min)")


if __name__ == "__main__":
    main()
