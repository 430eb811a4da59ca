"""Train every FCRNO2 variant of the paper's ablation; write a table of test metrics, Figure 8 (each variant's
predictions on the same test frames) and Figure 9 (the loss curves).

A finished variant (its metrics.json is there) is not trained again; an interrupted one resumes.
"""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.fcrno2.dataset import load_split
from cleannav.fcrno2.network import load_fcrno2
from cleannav.fcrno2.training import train_fcrno2, variant_samples
from cleannav.files import atomic_write_bytes, save_png
from cleannav.pipeline import stage_config
from cleannav.report.tables import ablation_table
from cleannav.results import loss_chart, loss_curves


def variant_config(cfg: DictConfig, name: str) -> DictConfig:
    """train_fcrno2's own config with the ablation's `train` overrides, then the variant's."""
    out = Path(cfg.out) / name
    vcfg = stage_config(
        "train_fcrno2", cfg.train, cfg.variants[name], data=cfg.data, out=str(out), **{"logger.name": f"ablate_{name}"}
    )
    vcfg.resume = (out / "checkpoint.pt").exists()
    return vcfg


@hydra.main(config_path="config", config_name="ablate_fcrno2", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, "recipes/config/ablate_fcrno2.yaml (with its overrides)")
    for name in cfg.variants:  # every variant composed and checked before the first one trains
        variant_config(cfg, name)
    out, results = Path(cfg.out), {}
    for name in cfg.variants:
        vcfg = variant_config(cfg, name)
        done = Path(vcfg.out) / "metrics.json"
        results[name] = json.loads(done.read_text()) if done.exists() else train_fcrno2(vcfg)
    atomic_write_bytes(out / "results.json", json.dumps(results, indent=2).encode())
    atomic_write_bytes(out / "table.md", ablation_table(results).encode())
    for task, series in loss_curves(out, list(results)).items():
        save_png(out / f"loss_{task}.png", loss_chart(series, task))
    models = {name: load_fcrno2(out / name / "checkpoint.pt") for name in cfg.variants}
    save_png(
        out / "samples.png",
        variant_samples(
            models, load_split(cfg.data, "test"), variant_config(cfg, next(iter(models))).loss.dirt_threshold
        ),
    )
    print(ablation_table(results))
    print(f"written: {out / 'table.md'}, {out / 'loss_depth.png'}, {out / 'loss_dirt.png'}, {out / 'samples.png'}")


if __name__ == "__main__":
    main()
