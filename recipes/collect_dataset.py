"""Collect the FCRNO2 dataset: RGB, metric depth and dirt truth per frame, in train/val/test splits."""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.fcrno2.dataset import SOURCE, collect, dataset_settings


@hydra.main(config_path="config", config_name="collect_dataset", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, SOURCE)
    path = collect(dataset_settings(cfg), Path(cfg.out), progress=cfg.progress)
    meta = json.loads((path / "meta.json").read_text())
    print(f"dataset {path}: {meta['counts']} frames, {meta['frames_per_second']:.1f} frames/s")


if __name__ == "__main__":
    main()
