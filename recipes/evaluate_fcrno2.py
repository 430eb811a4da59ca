"""A trained FCRNO2 (its checkpoint, or the one inside a policy file) on splits of a dataset: depth AbsRel,
RMSE and delta thresholds, dirt pixel precision / recall / F1 / IoU and spot recall at the spot false-positive
rate; printed, and written to `out` (JSON) when given. E.g. perception on rooms it never saw:
    python recipes/collect_dataset.py test_world=unseen frames=2220 test_fraction=0.45 val_fraction=0.05 out=data/unseen
    python recipes/evaluate_fcrno2.py checkpoint=pretrained/cleannav.pt data=data/unseen"""

from __future__ import annotations

import json
from pathlib import Path

import hydra
import torch
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.fcrno2.config import EVALUATE_SOURCE
from cleannav.fcrno2.dataset import load_split
from cleannav.fcrno2.losses import bce
from cleannav.fcrno2.network import load_fcrno2
from cleannav.fcrno2.training import evaluate
from cleannav.files import atomic_write_bytes


@hydra.main(config_path="config", config_name="evaluate_fcrno2", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, EVALUATE_SOURCE)
    model = load_fcrno2(cfg.checkpoint)
    splits = {split: load_split(cfg.data, split) for split in cfg.splits}  # every split checked before the first runs
    result = {
        split: evaluate(model, data, torch.device("cpu"), bce, cfg.dirt_threshold, precision=cfg.precision)
        for split, data in splits.items()
    }
    for split, metrics in result.items():
        print(split, " ".join(f"{k}={v:.4f}" for k, v in metrics.items()))
    if cfg.out:
        atomic_write_bytes(
            Path(cfg.out),
            json.dumps(
                {"checkpoint": cfg.checkpoint, "data": cfg.data, "precision": cfg.precision, **result}, indent=2
            ).encode(),
        )
        print(f"written: {cfg.out}")


if __name__ == "__main__":
    main()
