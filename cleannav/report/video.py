"""Episode videos: what the robot saw (RGB) beside what it perceived (depth, dirt) and, for the demo, its route
so far seen from above; MP4 files for the loggers, GIF for pages (every browser and Markdown viewer shows one)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch
from PIL import Image
from tensordict import TensorDictBase

from cleannav.files import atomic_write
from cleannav.report.images import colour_depth
from cleannav.report.route_map import draw_route_map, route_from_rollout
from envs import World


def episode_video(rollout: TensorDictBase, depth_m_per_byte: float) -> np.ndarray:
    """Frames (T, H, 3W, 3) uint8 of RGB | depth (its bytes at `depth_m_per_byte` metres each, as perception wrote
    them: `cleannav.perception.DEPTH_M_PER_BYTE`) | dirt (the dirt crop sits at the bottom, as seen); a view the
    robot does not perceive (a single-view Q-network) stays black."""
    rgb = rollout["next", "pixels"].numpy()
    t, h, w, _ = rgb.shape
    depth, dirt = np.zeros((t, h, w, 3), np.uint8), np.zeros((t, h, w, 3), np.uint8)
    keys = rollout["next"].keys()
    if "depth" in keys:
        metres = rollout["next", "depth"][:, 0].numpy() * depth_m_per_byte
        depth = np.stack([cv2.resize(colour_depth(d), (w, h), interpolation=cv2.INTER_NEAREST) for d in metres])
    if "dirt" in keys:
        crop = rollout["next", "dirt"][:, 0].numpy()
        dirt[:, h - crop.shape[1] :, :, :] = np.stack([cv2.resize(c, (w, crop.shape[1])) for c in crop])[..., None]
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


def with_route(frames: np.ndarray, rollout: TensorDictBase, world: World) -> np.ndarray:
    """`frames` (T, H, W, 3) with a top-down panel of the route so far (red), bumps (blue), dirt (filled: still
    dirty) on their right, H pixels square."""
    poses, bumps = route_from_rollout(rollout)
    counts = rollout["next", "bumps"].reshape(-1)
    bumped_by = np.cumsum((counts - torch.cat([rollout["bumps"][:1].reshape(-1), counts[:-1]]) > 0).numpy())
    h = frames.shape[1]
    panels = [
        cv2.resize(draw_route_map(world, poses[: t + 2], bumps[: bumped_by[t]]), (h, h), interpolation=cv2.INTER_AREA)
        for t in range(len(frames))
    ]
    return np.concatenate([frames, np.stack(panels)], axis=2)


def save_gif(path: Path, frames: np.ndarray, fps: int = 10, scale: float = 1.0) -> Path:
    """Write RGB frames (T, H, W, 3) as a looping GIF (Pillow), scaled by `scale`, atomically."""
    h, w = frames.shape[1:3]
    size = (int(round(w * scale)), int(round(h * scale)))
    images = [Image.fromarray(frame).resize(size, Image.NEAREST) for frame in frames]

    def write(tmp: Path) -> None:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)

    return atomic_write(path, write)
