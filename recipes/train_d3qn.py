"""Train D3QNI2 on the cleaning task: a Table I preset (experiment=table1_N) or any override."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from cleannav.d3qn.training import train_d3qn, training_summary
from cleannav.sweeps import job_out


@hydra.main(config_path="config", config_name="train_d3qn", version_base=None)
def main(cfg: DictConfig) -> None:
    cfg = job_out(cfg)  # a multirun job writes into its own folder
    result = train_d3qn(cfg)
    s = training_summary(result)
    print(
        f"{s['episodes']} episodes, {s['frames']} frames in {s['wall_minutes_this_run']:.1f} min this run "
        f"({s['training_minutes_total']:.1f} min in all); mean episode reward: first 50 {s['reward_first_50']:.3f}, "
        f"last 50 {s['reward_last_50']:.3f}"
    )
    print(f"checkpoint: {cfg.out}/checkpoint.pt")
    if result["interrupted"]:
        print("stopped by Ctrl-C: the same command with resume=true goes on from the checkpoint")


if __name__ == "__main__":
    main()
