"""Top-down pictures of an episode (paper Figures 11 and 12): route red, bumps blue, start orange,
dirt brown (filled when still dirty, a ring once visited), obstacles grey; and a grid of them, one a room."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
from tensordict import TensorDictBase

from cleannav.files import read_png, save_png
from envs.geometry import polygon
from envs.world import VISIT_RADIUS, Cylinder, World

# RGB colours
ROUTE, BUMP, START, DIRT, OBSTACLE, WALL = (
    (220, 40, 40),
    (20, 90, 200),
    (255, 150, 0),
    (130, 70, 30),
    (150, 150, 150),
    (60, 60, 60),
)
MARGIN = 20


def route_from_rollout(rollout: TensorDictBase) -> tuple[np.ndarray, np.ndarray]:
    """The route (N + 1, 3) poses and the bump positions (M, 2) of a single-env rollout."""
    poses = np.concatenate([rollout["pose"][:1].numpy(), rollout["next", "pose"].numpy()], axis=0)
    bumps = rollout["next", "bumps"].reshape(-1).numpy()
    hit = np.flatnonzero(np.diff(np.concatenate([rollout["bumps"][:1].reshape(-1).numpy(), bumps])) > 0)
    return poses.astype(np.float64), poses[hit + 1, :2].astype(np.float64)


def draw_route_map(
    world: World, poses: np.ndarray, bumps: np.ndarray, px_per_m: float = 60.0, title: str | None = None
) -> np.ndarray:
    """The picture as an RGB uint8 image, the map square under its title band (if titled); a spot counts as
    visited when the route came within 0.5 m."""
    side = int(round(world.size * px_per_m)) + 2 * MARGIN
    image = np.full((side, side, 3), 255, np.uint8)

    def px(points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        x = MARGIN + (points[:, 0] + world.size / 2) * px_per_m
        y = MARGIN + (world.size / 2 - points[:, 1]) * px_per_m
        return np.round(np.stack([x, y], axis=1)).astype(np.int32)

    half = world.size / 2
    cv2.rectangle(image, tuple(px([[-half, half]])[0]), tuple(px([[half, -half]])[0]), WALL, 3)
    for obstacle in world.obstacles:
        if isinstance(obstacle, Cylinder):
            cv2.circle(image, tuple(px([[obstacle.x, obstacle.y]])[0]), int(obstacle.radius * px_per_m), OBSTACLE, -1)
        else:
            cv2.fillPoly(image, [px(polygon(obstacle))], OBSTACLE)
    centers = world.dirt_centers
    for cx, cy in centers:
        visited = len(poses) and np.hypot(poses[:, 0] - cx, poses[:, 1] - cy).min() < VISIT_RADIUS
        corner = world.tile / 2
        a, b = px([[cx - corner, cy + corner]])[0], px([[cx + corner, cy - corner]])[0]
        cv2.rectangle(image, tuple(a), tuple(b), DIRT, 2 if visited else -1)
    if len(poses) > 1:
        cv2.polylines(image, [px(poses[:, :2])], False, ROUTE, 2)
    for point in px(bumps):
        cv2.circle(image, tuple(point), 4, BUMP, -1)
    if len(poses):
        cv2.circle(image, tuple(px(poses[:1, :2])[0]), 7, START, -1)
    return np.concatenate([title_band(title, side), image]) if title else image


def title_band(title: str, width: int) -> np.ndarray:
    """A white band holding each line of `title` in letters about 1/30 of the map's width tall (readable where a
    page shows the map at a third of its size), a line shrunk to fit the width where it is longer."""
    height = max(24, width // 16)
    lines = title.split("\n")
    band = np.full((height * len(lines), width, 3), 255, np.uint8)
    for k, line in enumerate(lines):
        size = height / 40
        size *= min(1.0, (width - 2 * MARGIN) / cv2.getTextSize(line, cv2.FONT_HERSHEY_SIMPLEX, size, 1)[0][0])
        cv2.putText(
            band,
            line,
            (MARGIN, int(height * (k + 0.75))),
            cv2.FONT_HERSHEY_SIMPLEX,
            size,
            (0, 0, 0),
            2 if size >= 0.6 else 1,
            cv2.LINE_AA,
        )
    return band


def save_route_map(
    path: str | Path, world: World, poses: np.ndarray, bumps: np.ndarray, title: str | None = None
) -> Path:
    """Draw the picture and write it as a PNG, atomically."""
    return save_png(path, draw_route_map(world, poses, bumps, title=title))


def route_grid(pictures: list[str], labels: list[tuple[str, str]], tile: int = 260, columns: int = 6) -> np.ndarray:
    """Route maps side by side, `columns` a row, each `tile` pixels square under its two label lines (the
    room, then how the run went, each shrunk to the tile's width), on white; each map's own title band is
    cut off (the map is the picture's bottom square), the labels saying the same."""
    band = 40
    rows = math.ceil(len(pictures) / columns)
    grid = np.full((rows * (tile + band), min(columns, len(pictures)) * tile, 3), 255, np.uint8)
    for k, (picture, (room, run)) in enumerate(zip(pictures, labels)):
        r, c = divmod(k, columns)
        top, left = r * (tile + band), c * tile
        for text, y, size, colour in ((room, 17, 0.55, (0, 0, 0)), (run, 35, 0.45, (60, 60, 60))):
            width = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, size, 1)[0][0]
            size *= min(1.0, (tile - 24) / width)
            cv2.putText(grid, text, (left + 6, top + y), cv2.FONT_HERSHEY_SIMPLEX, size, colour, 1, cv2.LINE_AA)
        image = read_png(picture)
        image = image[image.shape[0] - image.shape[1] :]
        grid[top + band : top + band + tile, left : left + tile] = cv2.resize(
            image, (tile, tile), interpolation=cv2.INTER_AREA
        )
    return grid
