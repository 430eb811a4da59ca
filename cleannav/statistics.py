"""Intervals for suite figures: a 95 % bootstrap over rooms (SciPy's `scipy.stats.bootstrap`, percentile method).

The runs of one room share its layout, so they are not independent draws: each resample draws whole rooms with
replacement and pools their runs (a cluster bootstrap), and the interval says how much a figure would move on
another set of rooms of the same kind."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.stats import bootstrap

LEVEL = 0.95
RESAMPLES = 9999
CAP = 1e12
"""Statistics are capped here while resampled (infinity, a median on a run that did not finish, would make the
percentiles' interpolation undefined) and read back as infinite."""


NAN_AWARE = {np.mean: np.nanmean, np.median: np.nanmedian}
"""The statistics a room bootstrap takes, each with its NaN-skipping twin: the resampled rooms are padded with NaN
to one run count, so every resample is pooled at once (SciPy's vectorized bootstrap)."""


def room_bootstrap(
    rooms: Sequence[Sequence[float]],
    statistic: Callable[[np.ndarray], float],
    seed: int = 0,
    resamples: int = RESAMPLES,
    level: float = LEVEL,
) -> tuple[float, float]:
    """The `level` percentile interval of `statistic` (`np.mean` or `np.median`) over the pooled runs of `rooms`
    (each room a list of its runs' values), rooms resampled with replacement `resamples` times from `seed`. One
    room gives its own value twice."""
    if statistic not in NAN_AWARE:
        raise ValueError(f"statistic: a room bootstrap takes np.mean or np.median, got {statistic!r}")
    values = [np.asarray(room, dtype=float) for room in rooms]
    if not values:
        raise ValueError("rooms: a bootstrap over rooms needs at least one room")
    if len(values) == 1:
        point = float(statistic(values[0]))
        return point, point
    padded = np.full((len(values), max(len(v) for v in values)), np.nan)
    for row, room in zip(padded, values):
        row[: len(room)] = room

    def pooled(picked: np.ndarray, axis: int = -1) -> np.ndarray:
        runs = padded[picked.astype(int)]  # (..., rooms drawn, runs)
        return np.minimum(NAN_AWARE[statistic](runs.reshape(*runs.shape[:-2], -1), axis=-1), CAP)

    result = bootstrap(
        (np.arange(len(values)),),
        pooled,
        n_resamples=resamples,
        confidence_level=level,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    low, high = (float(x) for x in (result.confidence_interval.low, result.confidence_interval.high))
    return tuple(math.inf if x >= CAP else x for x in (low, high))


def finite_or_none(value: float) -> float | None:
    """`value`, or None where it is infinite (a median that falls on a run that did not finish)."""
    return value if math.isfinite(value) else None
