"""Line charts drawn with OpenCV (no plotting library in the stack): loss curves, coverage curves."""

from __future__ import annotations

from typing import Mapping, Sequence

import cv2
import numpy as np


PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
           (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]
"""RGB colours, one per series (the tab10 palette)."""


def line_chart(series: Mapping[str, tuple[Sequence[float], Sequence[float]]], title: str, xlabel: str,
               ylabel: str, size: tuple[int, int] = (640, 420)) -> np.ndarray:
    """An RGB uint8 chart of named (x, y) series with axes, tick labels and a legend."""
    width, height = size
    image = np.full((height, width, 3), 255, np.uint8)
    left, right, top, bottom = 70, 20, 30, 50
    xs = np.concatenate([np.asarray(x, float) for x, _ in series.values()] or [np.zeros(1)])
    ys = np.concatenate([np.asarray(y, float) for _, y in series.values()] or [np.zeros(1)])
    x0, x1 = float(xs.min()), float(xs.max()) if xs.max() > xs.min() else float(xs.min()) + 1
    y0, y1 = float(ys.min()), float(ys.max()) if ys.max() > ys.min() else float(ys.min()) + 1

    def to_px(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        px = left + (np.asarray(x, float) - x0) / (x1 - x0) * (width - left - right)
        py = height - bottom - (np.asarray(y, float) - y0) / (y1 - y0) * (height - top - bottom)
        return np.stack([px, py], axis=1).round().astype(np.int32)

    black, grey, font = (0, 0, 0), (220, 220, 220), cv2.FONT_HERSHEY_SIMPLEX
    for k in range(5):
        fx, fy = x0 + (x1 - x0) * k / 4, y0 + (y1 - y0) * k / 4
        (gx, _), (_, gy) = to_px([fx], [y0])[0], to_px([x0], [fy])[0]
        cv2.line(image, (gx, top), (gx, height - bottom), grey, 1)
        cv2.line(image, (left, gy), (width - right, gy), grey, 1)
        cv2.putText(image, f"{fx:.4g}", (gx - 15, height - bottom + 15), font, 0.35, black, 1, cv2.LINE_AA)
        cv2.putText(image, f"{fy:.3g}", (5, gy + 4), font, 0.35, black, 1, cv2.LINE_AA)
    cv2.rectangle(image, (left, top), (width - right, height - bottom), black, 1)
    for i, (name, (x, y)) in enumerate(series.items()):
        colour = PALETTE[i % len(PALETTE)]
        points = to_px(x, y)
        if len(points) > 1:
            cv2.polylines(image, [points], False, colour, 2, cv2.LINE_AA)
        elif len(points) == 1:
            cv2.circle(image, tuple(points[0]), 3, colour, -1)
        cv2.line(image, (left + 10, top + 15 + 16 * i), (left + 30, top + 15 + 16 * i), colour, 2)
        cv2.putText(image, name, (left + 35, top + 19 + 16 * i), font, 0.4, black, 1, cv2.LINE_AA)
    (title_width, _), _ = cv2.getTextSize(title, font, 0.5, 1)  # right-aligned: the y label holds the top left
    cv2.putText(image, title, (width - right - title_width, top - 10), font, 0.5, black, 1, cv2.LINE_AA)
    cv2.putText(image, xlabel, (width // 2 - 40, height - 12), font, 0.45, black, 1, cv2.LINE_AA)
    cv2.putText(image, ylabel, (5, top - 10), font, 0.4, black, 1, cv2.LINE_AA)
    return image
