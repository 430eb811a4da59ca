"""Collect the FCRNO2 dataset: RGB, metric depth and dirt truth per frame, in train/val/test splits."""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from cleannav.fcrno2.dataset import CollectConfig, collect


@hydra.main(config_path="config", config_name="collect_dataset", version_base=None)
def main(cfg: DictConfig) -> None:
    settings = OmegaConf.to_container(cfg, resolve=True)
    out, progress = Path(settings.pop("out")), settings.pop("progress")
    path = collect(CollectConfig(**settings), out, progress=progress)
    meta = json.loads((path / "meta.json").read_text())
    print(f"dataset {path}: {meta['counts']} frames, {meta['frames_per_second']:.1f} frames/s")


if __name__ == "__main__":
    main()
