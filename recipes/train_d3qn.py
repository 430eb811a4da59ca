"""Train D3QNI2 on the cleaning task: a Table I preset (experiment=table1_N) or any override."""

from __future__ import annotations

import hydra
import numpy as np
from omegaconf import DictConfig

from cleannav.d3qn_training import train_d3qn


@hydra.main(config_path="config", config_name="train_d3qn", version_base=None)
def main(cfg: DictConfig) -> None:
    result = train_d3qn(cfg)
    rewards = [h["reward"] for h in result["history"]]
    head, tail = np.mean(rewards[:50]) if rewards else float("nan"), np.mean(rewards[-50:]) if rewards else float("nan")
    print(f"{result['episodes']} episodes, {result['frames']} frames in {result['wall_seconds'] / 60:.1f} min; "
          f"mean episode reward: first 50 {head:.3f}, last 50 {tail:.3f}")
    print(f"checkpoint: {cfg.out}/checkpoint.pt")


if __name__ == "__main__":
    main()
