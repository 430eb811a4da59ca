"""Write the committed `results/` (Table I's training figures, Fig. 10, Table II, the FCRNO2 ablation, the
unseen-room and apartments benchmarks) from the runs' own outputs named in recipes/config/report_results.yaml
(`cleannav.results`)."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from cleannav.configs import check_config
from cleannav.results import SOURCE, write_results


@hydra.main(config_path="config", config_name="report_results", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, SOURCE)
    training = OmegaConf.to_container(cfg.training, resolve=True)
    written = write_results(
        Path(cfg.out),
        training,
        list(cfg.evaluations),
        cfg.ablation,
        cfg.window,
        dict(cfg.captions),
        dict(cfg.paper_rows),
        None if cfg.figures is None else OmegaConf.to_container(cfg.figures),
        OmegaConf.to_container(cfg.suites, resolve=True),
        OmegaConf.to_container(cfg.heldout_suites, resolve=True),
        OmegaConf.to_container(cfg.apartments_suites, resolve=True),
    )
    print("written: " + ", ".join(str(p) for p in written))


if __name__ == "__main__":
    main()
