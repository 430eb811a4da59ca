"""Colourings shared by every picture: depth in metres on viridis, a 0..1 image in grey (RGB uint8)."""

from __future__ import annotations

import cv2
import numpy as np

DEPTH_VIEW_MAX = 8.0
"""Depth pictures map 0..8 m onto the colour scale."""


def colour_depth(depth: np.ndarray, max_m: float = DEPTH_VIEW_MAX) -> np.ndarray:
    """(H, W) metres as an (H, W, 3) RGB uint8 viridis picture."""
    scaled = (np.clip(np.asarray(depth, np.float32) / max_m, 0, 1) * 255).astype(np.uint8)
    return np.ascontiguousarray(cv2.applyColorMap(scaled, cv2.COLORMAP_VIRIDIS)[..., ::-1])


def gray(image: np.ndarray) -> np.ndarray:
    """(H, W) values in 0..1 as an (H, W, 3) RGB uint8 grey picture."""
    return np.repeat((np.clip(image, 0, 1) * 255).astype(np.uint8)[..., None], 3, axis=-1)
