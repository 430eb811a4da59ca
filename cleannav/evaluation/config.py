"""The schemas of `recipes/config/evaluate.yaml` and `random_episode.yaml` (values in the YAML files)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING

from cleannav.configs import COUNT, LoggerConfig, ranged, register

SOURCE = "recipes/config/evaluate.yaml (with its overrides)"
RANDOM_EPISODE_SOURCE = "recipes/config/random_episode.yaml (with its overrides)"


@dataclass
class EvaluateConfig:
    """`recipes/config/evaluate.yaml`; `policies` is a list of names or checkpoint paths (one bare name
    is one policy)."""

    world: str = MISSING
    policies: Any = MISSING
    runs: int = ranged(**COUNT)
    max_steps: int = ranged(**COUNT)
    seed: int = ranged(0, integer=True)
    stuck_steps: int = ranged(0, integer=True)
    stuck_distance: float = ranged(0)
    epsilons: list[float] = ranged(0, 1)
    progress_bars: bool = MISSING
    out: str = MISSING
    logger: LoggerConfig = MISSING


@dataclass
class RandomEpisodeConfig:
    """`recipes/config/random_episode.yaml`."""

    world: str = MISSING
    max_steps: int = ranged(**COUNT)
    seed: int = ranged(0, integer=True)
    out: str = MISSING


register(EvaluateConfig, "evaluate_schema")
register(RandomEpisodeConfig, "random_episode_schema")
