"""The schemas of `recipes/config/evaluate.yaml` and `random_episode.yaml` (values in the YAML files)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from omegaconf import MISSING

from cleannav.configs import COUNT, LoggerConfig, one_of, ranged, register
from cleannav.evaluation.policies import PERCEPTION_VARIANTS
from cleannav.navigation.registry import REFLEXES
from envs.cleaning_env import CONTACT_MODELS

SOURCE = "recipes/config/evaluate.yaml (with its overrides)"
RANDOM_EPISODE_SOURCE = "recipes/config/random_episode.yaml (with its overrides)"
AGGREGATE_SOURCE = "recipes/config/aggregate.yaml (with its overrides)"
COMPARE_SOURCE = "recipes/config/compare.yaml (with its overrides)"
CURVE_SOURCE = "recipes/config/learning_curve.yaml (with its overrides)"


@dataclass
class UnseenConfig:
    """The unseen-room suite (`cleannav.evaluation.suite.UnseenSuite`): how many procedural rooms, the first
    room's seed (never a training room's) and whether the shipped test world is in it."""

    rooms: int = ranged(**COUNT)
    first_seed: int = ranged(0, integer=True)
    with_test: bool = MISSING


@dataclass
class ApartmentsConfig:
    """The apartments suite (`cleannav.evaluation.suite.ApartmentSuite`): how many apartments and the first one's
    seed (never a training apartment's)."""

    rooms: int = ranged(**COUNT)
    first_seed: int = ranged(0, integer=True)


@dataclass
class RunsConfig:
    """How each run of a protocol goes, in whatever rooms: runs, step cap, first seed, the stuck rule and the contact
    model (`learning_curve.yaml`'s, and the test protocol's below)."""

    runs: int = ranged(**COUNT)
    max_steps: int = ranged(**COUNT)
    seed: int = ranged(0, integer=True)
    stuck_steps: int = ranged(0, integer=True)
    stuck_distance: float = ranged(0)
    contact: str = one_of(*CONTACT_MODELS)


@dataclass
class ProtocolConfig(RunsConfig):
    """The test protocol's settings, shared by `evaluate.yaml` and `aggregate.yaml`: the world, and how each run
    goes (`RunsConfig`)."""

    world: str = MISSING


@dataclass
class EvaluateConfig(ProtocolConfig):
    """`recipes/config/evaluate.yaml`; `policies` is a list of names or checkpoint paths (one bare name
    is one policy); `suite` (unseen, apartments, or a folder of world files) evaluates over a suite of rooms instead of
    `world`."""

    suite: Optional[str] = None
    unseen: UnseenConfig = MISSING
    apartments: ApartmentsConfig = MISSING
    policies: Any = MISSING
    scripted_eyes: str = MISSING
    epsilons: list[float] = ranged(0, 1)
    reflexes: list[str] = one_of(*REFLEXES)
    perceptions: list[str] = one_of(*PERCEPTION_VARIANTS)
    progress_bars: bool = MISSING
    workers: int = ranged(**COUNT)
    lockstep: int = ranged(0, integer=True)
    out: str = MISSING
    logger: LoggerConfig = MISSING


@dataclass
class RandomEpisodeConfig:
    """`recipes/config/random_episode.yaml`."""

    world: str = MISSING
    max_steps: int = ranged(**COUNT)
    seed: int = ranged(0, integer=True)
    out: str = MISSING


@dataclass
class AggregateConfig(ProtocolConfig):
    """`recipes/config/aggregate.yaml`: a sweep's folder, where to write (null: inside it), the protocol each job's
    robot is evaluated by, and the reward curves' window."""

    sweep: str = MISSING
    out: Optional[str] = None
    window: int = ranged(**COUNT)
    allow_missing: bool = MISSING


@dataclass
class CompareConfig:
    """`recipes/config/compare.yaml`: row `a` of the suite in `suite` against row `b` of `b_suite` (null: the same
    suite), written to `out` (null: inside the suite's folder)."""

    suite: str = MISSING
    a: str = MISSING
    b: str = MISSING
    b_suite: Optional[str] = None
    out: Optional[str] = None


@dataclass
class ValidationConfig:
    """The validation suite (`cleannav.evaluation.suite.ValidationSuite`): procedural rooms and as many apartments,
    from a training seed."""

    rooms: int = ranged(**COUNT)
    first_seed: int = ranged(0, integer=True)


@dataclass
class LearningCurveConfig(RunsConfig):
    """`recipes/config/learning_curve.yaml`: a training run (its folder, with snapshots) validated snapshot by
    snapshot by the protocol's settings (`RunsConfig`), written to `out`."""

    run: str = MISSING
    out: str = MISSING
    validation: ValidationConfig = MISSING
    workers: int = ranged(**COUNT)


register(EvaluateConfig, "evaluate_schema")
register(LearningCurveConfig, "learning_curve_schema")
register(CompareConfig, "compare_schema")
register(AggregateConfig, "aggregate_schema")
register(RandomEpisodeConfig, "random_episode_schema")
