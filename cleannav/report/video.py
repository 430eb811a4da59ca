"""Episode videos: what the robot saw (RGB) beside what it perceived (depth, dirt), as MP4 files."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from tensordict import TensorDictBase

from cleannav.files import atomic_write
from cleannav.perception import DEPTH_SCALE_M
from cleannav.report.images import colour_depth
from modules.d3qn import VIEWS


def episode_video(rollout: TensorDictBase) -> np.ndarray:
    """Frames (T, H, 3W, 3) uint8 of RGB | depth | dirt (the dirt crop sits at the bottom, as seen)."""
    rgb = rollout["next", "pixels"].numpy()
    t, h, w, _ = rgb.shape
    metres = rollout["next", "depth"][:, 0].numpy() / VIEWS["depth"].scale * DEPTH_SCALE_M
    depth = np.stack([cv2.resize(colour_depth(d), (w, h), interpolation=cv2.INTER_NEAREST) for d in metres])
    dirt = np.zeros((t, h, w, 3), np.uint8)
    crop = rollout["next", "dirt"][:, 0].numpy()
    dirt[:, h - crop.shape[1]:, :, :] = np.stack([cv2.resize(c, (w, crop.shape[1])) for c in crop])[..., None]
    return np.concatenate([rgb, depth, dirt], axis=2)


def save_video(path: Path, frames: np.ndarray, fps: int = 5) -> Path:
    """Write RGB frames as an MP4 (OpenCV's mp4v), atomically."""
    def write(tmp: Path) -> None:
        target = tmp.with_name(tmp.name + ".mp4")  # OpenCV picks the container by the extension
        writer = cv2.VideoWriter(str(target), cv2.VideoWriter_fourcc(*"mp4v"), fps, frames.shape[2:0:-1])
        for frame in frames:
            writer.write(np.ascontiguousarray(frame[..., ::-1]))
        writer.release()
        target.replace(tmp)
    return atomic_write(path, write)
