"""Line charts drawn with matplotlib (Agg, no screen): loss curves, reward curves, coverage curves, as RGB
arrays for PNG files and loggers alike."""

from __future__ import annotations

import textwrap
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

Series = Mapping[str, tuple[Sequence[float], Sequence[float]]]


def line_chart(
    series: Series,
    title: str,
    xlabel: str,
    ylabel: str,
    size: tuple[int, int] = (640, 420),
    integer_y: bool = False,
    bands: Mapping[str, tuple[Sequence[float], Sequence[float]]] | None = None,
    faint: Sequence[str] = (),
) -> np.ndarray:
    """An RGB uint8 chart (`size` in pixels) of named (x, y) series with a legend; `integer_y` puts y ticks
    on whole numbers only (counts), `bands` shades a (low, high) range under a series of the same name, the
    series named in `faint` are drawn thin and pale (raw values under their moving mean)."""
    dpi = 100
    figure, axes = plt.subplots(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    try:
        for name, (x, y) in series.items():
            (line,) = axes.plot(
                np.asarray(x, float),
                np.asarray(y, float),
                label=name,
                linewidth=0.8 if name in faint else 1.8,
                alpha=0.35 if name in faint else 1.0,
                marker="o" if len(x) == 1 else None,
            )
            if bands and name in bands:
                low, high = bands[name]
                axes.fill_between(np.asarray(x, float), low, high, color=line.get_color(), alpha=0.2, linewidth=0)
        axes.set_title(textwrap.fill(title, width=size[0] // 9), fontsize=11)  # ~9 px a character at 11 pt
        axes.set_xlabel(xlabel)
        axes.set_ylabel(ylabel)
        axes.grid(True, alpha=0.3)
        if integer_y:
            axes.yaxis.set_major_locator(MaxNLocator(integer=True))
        if series:
            axes.legend(fontsize=8, loc="best")
        figure.tight_layout()
        figure.canvas.draw()
        return np.ascontiguousarray(np.asarray(figure.canvas.buffer_rgba())[..., :3])
    finally:
        plt.close(figure)


def moving_average(values: Sequence[float], window: int) -> np.ndarray:
    """The mean of each value and the `window - 1` before it (fewer at the start)."""
    values = np.asarray(values, float)
    if len(values) == 0:
        return values
    sums = np.cumsum(np.insert(values, 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (sums[1:] - sums[np.arange(1, len(values) + 1) - counts]) / counts


def reward_chart(rewards: Sequence[float], title: str, window: int = 50) -> np.ndarray:
    """A training reward curve: each episode's reward and its moving mean over `window` episodes (Fig. 10)."""
    episodes = np.arange(1, len(rewards) + 1)
    return line_chart(
        {"episode reward": (episodes, rewards), f"mean of {window}": (episodes, moving_average(rewards, window))},
        title,
        "episode",
        "reward",
        faint=("episode reward",),
    )


def seeds_chart(groups: Mapping[str, Sequence[Sequence[float]]], window: int, title: str) -> np.ndarray:
    """Each group's reward curve over episodes: every seed's moving mean over `window` episodes, averaged over
    its seeds (up to its shortest seed's run), with a +- std band over seeds where it has more than one."""
    series, bands = {}, {}
    for name, rewards in groups.items():
        curves = [moving_average(r, window) for r in rewards if len(r)]
        length = min(len(c) for c in curves)
        stacked = np.stack([c[:length] for c in curves])
        mean, std = stacked.mean(0), stacked.std(0)
        label = f"{name} ({len(curves)} seeds)" if len(curves) > 1 else name
        series[label] = (np.arange(1, length + 1), mean)
        if len(curves) > 1:
            bands[label] = (mean - std, mean + std)
    return line_chart(series, title, "episode", "reward", size=(800, 480), bands=bands)
