"""Range checks of numeric config values, so that a bad value or override names its file and field.

Hydra checks a value's type against the YAML only loosely (an override may be any number), so the
recipes state the ranges their numbers need here, in one table per config.
"""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import DictConfig, OmegaConf


@dataclass(frozen=True)
class Range:
    """An allowed interval; `open_low` excludes `low` itself, `optional` also allows null."""

    low: float | None = None
    high: float | None = None
    integer: bool = False
    open_low: bool = False
    optional: bool = False

    def describe(self) -> str:
        kind = "an integer" if self.integer else "a number"
        if self.high is None:
            return f"{kind} {'>' if self.open_low else '>='} {self.low}"
        return f"{kind} in {'(' if self.open_low else '['}{self.low}, {self.high}]"

    def allows(self, value: object) -> bool:
        if value is None:
            return self.optional
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (self.integer and not isinstance(value, int)):
            return False
        above = value > self.low if self.open_low else value >= self.low
        return above and (self.high is None or value <= self.high)


def check_ranges(cfg: DictConfig, source: str, ranges: dict[str, Range]) -> None:
    """Raise ValueError naming `source` and the dotted field of the first value outside its range."""
    for key, allowed in ranges.items():
        value = OmegaConf.select(cfg, key)
        if not allowed.allows(value):
            null = " or null" if allowed.optional else ""
            raise ValueError(f"{source}: {key} must be {allowed.describe()}{null}, got {value!r}")
