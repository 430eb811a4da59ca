"""Train FCRNO2 on a collected dataset; prints the validation and test metrics at the end."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from cleannav.fcrno2.training import train_fcrno2
from cleannav.sweeps import job_out


@hydra.main(config_path="config", config_name="train_fcrno2", version_base=None)
def main(cfg: DictConfig) -> None:
    cfg = job_out(cfg)  # a multirun job writes into its own folder
    result = train_fcrno2(cfg)
    for split in ("val", "test"):
        print(split, " ".join(f"{k}={v:.4f}" for k, v in result[split].items()))
    print(f"checkpoint: {cfg.out}/checkpoint.pt")


if __name__ == "__main__":
    main()
