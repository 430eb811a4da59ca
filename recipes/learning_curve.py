"""A training run's learning curve: every snapshot's network alone on the validation suite (training-seed rooms and
apartments) beside the oracle, and the run's reward per episode; writes curve.json, curve.png and reward.png."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.evaluation.config import CURVE_SOURCE
from cleannav.evaluation.curve import learning_curve
from cleannav.evaluation.protocol import Protocol, run_pool
from cleannav.evaluation.suite import ValidationSuite


@hydra.main(config_path="config", config_name="learning_curve", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, CURVE_SOURCE)
    protocol = Protocol.from_config(cfg)
    suite = ValidationSuite(**cfg.validation)
    out = Path(cfg.out)
    with run_pool(cfg.workers) as pool:
        curve = learning_curve(Path(cfg.run).expanduser(), out, suite, protocol, pool)
    for point in curve["points"]:
        print(f"episode {point['episodes']}: finished {point['finished_fraction']:.2f} {point['finished_interval']}")
    print(f"written: {out / 'curve.json'}, {out / 'curve.png'}, {out / 'reward.png'}")


if __name__ == "__main__":
    main()
