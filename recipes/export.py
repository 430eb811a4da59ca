"""Export a trained D3QNI2 run as one self-contained policy file (`cleannav.d3qn.policy_file`)."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.d3qn.config import EXPORT_SOURCE
from cleannav.d3qn.policy_file import export_policy, load_robot


@hydra.main(config_path="config", config_name="export", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, EXPORT_SOURCE)
    path = export_policy(Path(cfg.run).expanduser(), Path(cfg.out).expanduser(), cfg.encoding, _path(cfg.eyes))
    summary = load_robot(path).training["summary"]
    print(
        f"{path}: {path.stat().st_size / 2**20:.1f} MB ({cfg.encoding}); trained {summary['episodes']} episodes, "
        f"{summary['frames']:,} frames, mean reward of the last 50 episodes {summary['reward_last_50']:+.2f}"
    )


def _path(value: str | None) -> Path | None:
    return None if value is None else Path(value).expanduser()


if __name__ == "__main__":
    main()
