"""FCRNO2 metrics: depth (AbsRel, RMSE, delta thresholds) and dirt (pixels and whole spots).

Each metric is kept as running sums so a split is scored batch by batch and then `summary()`.
"""

from __future__ import annotations

import collections

import cv2
import numpy as np
import torch

MIN_SPOT_PIXELS = 3
"""A connected dirt region smaller than this (in the truth or the prediction) is not a spot."""
SPOT_COVER = 0.5
"""A visible spot is found when the predicted mask covers at least half of its pixels."""


class DepthMetrics:
    """AbsRel, RMSE and delta < 1.25^k on valid pixels (truth > 0)."""

    def __init__(self) -> None:
        self.sums = collections.Counter()

    def update(self, pred: torch.Tensor, target: torch.Tensor) -> None:
        valid = target > 0
        p, t = pred[valid].double().clamp_min(1e-3), target[valid].double()
        ratio = torch.maximum(p / t, t / p)
        self.sums["n"] += int(valid.sum())
        self.sums["abs_rel"] += float(((p - t).abs() / t).sum())
        self.sums["sq"] += float(((p - t) ** 2).sum())
        for k in (1, 2, 3):
            self.sums[f"delta{k}"] += int((ratio < 1.25**k).sum())

    def summary(self) -> dict[str, float]:
        n = max(self.sums["n"], 1)
        out = {"abs_rel": self.sums["abs_rel"] / n, "rmse": (self.sums["sq"] / n) ** 0.5}
        out.update({f"delta{k}": self.sums[f"delta{k}"] / n for k in (1, 2, 3)})
        return out


class DirtMetrics:
    """Pixel precision, recall, F1 and IoU; spot recall and the false-positive rate of predicted spots.

    The false-positive rate is the share of predicted spots (connected regions) that touch no true
    dirt pixel, as the detection references report it.
    """

    def __init__(self) -> None:
        self.sums = collections.Counter()

    def update(self, pred: torch.Tensor, target: torch.Tensor) -> None:
        """`pred` and `target` are boolean masks (N, 1, H, W) or (N, H, W)."""
        pred, target = pred.bool().reshape(-1, *pred.shape[-2:]), target.bool().reshape(-1, *target.shape[-2:])
        self.sums["tp"] += int((pred & target).sum())
        self.sums["fp"] += int((pred & ~target).sum())
        self.sums["fn"] += int((~pred & target).sum())
        for p, t in zip(pred.numpy().astype(np.uint8), target.numpy().astype(np.uint8)):
            self._spots(p, t)

    def _spots(self, pred: np.ndarray, target: np.ndarray) -> None:
        n, labels, stats, _ = cv2.connectedComponentsWithStats(target, connectivity=8)
        for k in range(1, n):
            if stats[k, cv2.CC_STAT_AREA] >= MIN_SPOT_PIXELS:
                self.sums["spots"] += 1
                self.sums["found"] += int(pred[labels == k].mean() >= SPOT_COVER)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(pred, connectivity=8)
        for k in range(1, n):
            if stats[k, cv2.CC_STAT_AREA] >= MIN_SPOT_PIXELS:
                self.sums["predicted"] += 1
                self.sums["false"] += int(not target[labels == k].any())

    def summary(self) -> dict[str, float]:
        s = self.sums
        precision = s["tp"] / max(s["tp"] + s["fp"], 1)
        recall = s["tp"] / max(s["tp"] + s["fn"], 1)
        return {
            "precision": precision,
            "recall": recall,
            "f1": 2 * precision * recall / max(precision + recall, 1e-12),
            "iou": s["tp"] / max(s["tp"] + s["fp"] + s["fn"], 1),
            "spot_recall": s["found"] / max(s["spots"], 1),
            "spot_fp_rate": s["false"] / max(s["predicted"], 1),
            "spots": float(s["spots"]),
        }
