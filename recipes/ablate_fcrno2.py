"""Train every FCRNO2 variant of the paper's ablation; write a table of test metrics and Figure 9.

A finished variant (its metrics.json is there) is not trained again; an interrupted one resumes.
"""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.checkpoints import load_checkpoint
from cleannav.configs import check_config
from cleannav.fcrno2.network import CHECKPOINT_KIND
from cleannav.fcrno2.training import train_fcrno2
from cleannav.pipeline import stage_config
from cleannav.files import atomic_write_bytes, save_png
from cleannav.report.charts import line_chart

COLUMNS = ["depth/abs_rel", "depth/rmse", "depth/delta1", "depth/delta2", "depth/delta3", "dirt/precision",
           "dirt/recall", "dirt/f1", "dirt/iou", "dirt/spot_recall", "dirt/spot_fp_rate"]


def variant_config(cfg: DictConfig, name: str) -> DictConfig:
    """train_fcrno2's own config with the ablation's `train` overrides, then the variant's."""
    out = Path(cfg.out) / name
    vcfg = stage_config("train_fcrno2", cfg.train, cfg.variants[name], data=cfg.data, out=str(out),
                        **{"logger.name": f"ablate_{name}"})
    vcfg.resume = (out / "checkpoint.pt").exists()
    return vcfg


def table(results: dict[str, dict]) -> str:
    lines = ["| variant | " + " | ".join(COLUMNS) + " |", "|---" * (len(COLUMNS) + 1) + "|"]
    for name, result in results.items():
        cells = [f"{result['test'][c]:.3f}" if c in result["test"] else "-" for c in COLUMNS]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@hydra.main(config_path="config", config_name="ablate_fcrno2", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, "recipes/config/ablate_fcrno2.yaml (with its overrides)")
    for name in cfg.variants:  # every variant composed and checked before the first one trains
        variant_config(cfg, name)
    out, results, curves = Path(cfg.out), {}, {"depth": {}, "dirt": {}}
    for name in cfg.variants:
        vcfg = variant_config(cfg, name)
        done = Path(vcfg.out) / "metrics.json"
        results[name] = json.loads(done.read_text()) if done.exists() else train_fcrno2(vcfg)
        history = load_checkpoint(Path(vcfg.out) / "checkpoint.pt", CHECKPOINT_KIND)["history"]
        for task in curves:
            if f"val/{task}/loss" in history[0]:
                curves[task][name] = ([h["step"] * vcfg.optim.batch_size for h in history],
                                      [h[f"val/{task}/loss"] for h in history])
    atomic_write_bytes(out / "results.json", json.dumps(results, indent=2).encode())
    atomic_write_bytes(out / "table.md", table(results).encode())
    for task, series in curves.items():
        save_png(out / f"loss_{task}.png", line_chart(series, f"validation {task} loss (paper Figure 9)",
                                                      "training images seen", "loss"))
    print(table(results))
    print(f"written: {out / 'table.md'}, {out / 'loss_depth.png'}, {out / 'loss_dirt.png'}")


if __name__ == "__main__":
    main()
