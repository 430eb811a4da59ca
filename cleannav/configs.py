"""Typed config schemas and the one check every recipe runs before it writes anything.

Each recipe's YAML (recipes/config/<recipe>.yaml) and each option of a swappable component (a hydra
config group: `reward=paper`, `replay=uniform`, ...) is paired with a dataclass schema registered in
hydra's ConfigStore (`register`), as BenchMARL does: hydra then refuses unknown keys and values of the
wrong type while it composes. The values live in the YAML files only; a schema states types, allowed
ranges (`ranged`) and allowed names (`one_of`), which `check_config` enforces with an error that names
the config file and the dotted field.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf


@dataclass(frozen=True)
class Range:
    """An allowed interval; `open_low` excludes `low` itself, `optional` also allows null; for a list:
    every item (and the list not empty)."""

    low: float | None = None
    high: float | None = None
    integer: bool = False
    open_low: bool = False
    optional: bool = False

    def describe(self) -> str:
        kind = "an integer" if self.integer else "a number"
        if self.low is None:
            text = f"{kind} <= {self.high}"
        elif self.high is None:
            text = f"{kind} {'>' if self.open_low else '>='} {self.low}"
        else:
            text = f"{kind} in {'(' if self.open_low else '['}{self.low}, {self.high}]"
        return text + (" or null" if self.optional else "")

    def allows(self, value: object) -> bool:
        if isinstance(value, (list, tuple)):
            return bool(value) and all(self.allows(v) for v in value)
        if value is None:
            return self.optional
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or (self.integer and not isinstance(value, int))
        ):
            return False
        above = self.low is None or (value > self.low if self.open_low else value >= self.low)
        return above and (self.high is None or value <= self.high)


@dataclass(frozen=True)
class OneOf:
    """Allowed names; for a list, every item must be one of them (and the list not empty)."""

    names: tuple[str, ...]

    def describe(self) -> str:
        return f"one of {', '.join(self.names)}"

    def allows(self, value: object) -> bool:
        if isinstance(value, (list, tuple)):
            return bool(value) and all(v in self.names for v in value)
        return value in self.names


def ranged(
    low: float | None = None,
    high: float | None = None,
    *,
    integer: bool = False,
    open_low: bool = False,
    optional: bool = False,
) -> Any:
    """A schema field whose value (given in the YAML) must lie in a range."""
    return dataclasses.field(default=MISSING, metadata={"check": Range(low, high, integer, open_low, optional)})


def one_of(*names: str) -> Any:
    """A schema field whose value must be one of `names` (for a list: each item)."""
    return dataclasses.field(default=MISSING, metadata={"check": OneOf(tuple(names))})


COUNT = dict(low=1, integer=True)
POSITIVE = dict(low=0, open_low=True)


BACKENDS = ("wandb", "csv", "none")
"""Experiment loggers (`cleannav.loggers`)."""


@dataclass
class LoggerConfig:
    """`logger:` of every recipe that logs: the backend, wandb's mode and project, the run's name."""

    backend: str = one_of(*BACKENDS)
    mode: str = one_of("offline", "online")
    project: str = MISSING
    name: str = MISSING


@dataclass
class RunConfig:
    """What every training recipe ends with: the device (`auto`: CUDA when present), torch's CPU threads
    (null: torch's default, one per core), the seed, the output folder, whether to resume it, and the logger."""

    device: str = MISSING
    threads: Optional[int] = ranged(1, integer=True, optional=True)
    seed: int = ranged(0, integer=True)
    out: str = MISSING
    resume: bool = MISSING
    logger: LoggerConfig = MISSING


def register(node: type, name: str, group: str | None = None) -> None:
    """Store a schema in hydra's ConfigStore: a recipe's (`<recipe>_schema`) or a group option's."""
    ConfigStore.instance().store(name=name, node=node, group=group)


def check_config(cfg: DictConfig | Any, source: str) -> None:
    """Raise ValueError naming `source` and the dotted field of the first value its schema refuses,
    or of a value left unset; `cfg` is a composed config or a schema instance."""
    if isinstance(cfg, DictConfig):
        missing = sorted(OmegaConf.missing_keys(cfg))
        if missing:
            raise ValueError(f"{source}: {missing[0]} has no value")
        cfg = OmegaConf.to_object(cfg)
    _walk(cfg, "", source)


def _walk(node: Any, prefix: str, source: str) -> None:
    if dataclasses.is_dataclass(node):
        for f in dataclasses.fields(node):
            value, key = getattr(node, f.name), prefix + f.name
            if value is MISSING or value == MISSING:
                raise ValueError(f"{source}: {key} has no value")
            check = f.metadata.get("check")
            if check is not None and not check.allows(value):
                raise ValueError(f"{source}: {key} must be {check.describe()}, got {value!r}")
            _walk(value, key + ".", source)
    elif isinstance(node, dict):
        for key, value in node.items():
            _walk(value, f"{prefix}{key}.", source)
