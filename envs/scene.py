"""The pybullet scene of a world: tiled floor, dirt tiles, walls, obstacles, the robot's footprint and camera.

One `Scene` owns one pybullet DIRECT client, so each `ParallelEnv` worker builds its own. The robot
is kinematic: its pose is set directly and pybullet's closest-point query decides collisions.
"""

from __future__ import annotations

import math
import tempfile
import weakref
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from envs.geometry import triangle
from envs.world import ROBOT_RADIUS, Box, Cylinder, Obstacle, World

CAMERA_HEIGHT = 0.30
"""Camera height above the floor in metres (TurtleBot 2 with a Kinect, level, as in the papers CleanNav builds on)."""
CAMERA_HFOV = 60.0
"""Horizontal field of view in degrees."""
NEAR, FAR = 0.05, 20.0
WALL_HEIGHT, WALL_THICKNESS = 2.5, 0.2
ROBOT_HEIGHT = 0.11
GROUT_SHADE = np.array([140 / 205, 134 / 198, 126 / 184])
"""Grout lines are the floor colour darkened by these factors (140, 134, 126 for the shipped floor's 205, 198, 184)."""
DIRT_RGBA = (0.36, 0.22, 0.08, 1.0)
_HIDDEN_Z = -1.0
SLIDE_TOLERANCE = 0.005
"""A sliding step stops within 5 mm of where it would first touch (bisection of the step)."""


def _floor_texture(world: World, directory: Path) -> Path:
    """A floor image with one light square per tile and darker grout lines between them."""
    px = 16
    n = world.tiles_per_side
    floor = np.round(np.array(world.floor_color) * 255)
    grout = np.round(floor * GROUT_SHADE)
    image = np.empty((n * px, n * px, 3), np.uint8)
    image[:] = floor[::-1]
    for k in range(n + 1):
        image[max(k * px - 1, 0) : k * px + 1, :] = grout[::-1]
        image[:, max(k * px - 1, 0) : k * px + 1] = grout[::-1]
    path = directory / "floor.png"
    cv2.imwrite(str(path), image)
    return path


def _prism_mesh(side: float, yaw: float, height: float) -> tuple[list, list, list]:
    """Vertices, indices and per-face normals of an upright triangular prism at the origin."""
    base = triangle(side, yaw)
    bottom = [(float(x), float(y), 0.0) for x, y in base]
    top = [(float(x), float(y), height) for x, y in base]
    vertices, normals, indices = [], [], []

    def face(corners: list, normal: tuple) -> None:
        start = len(vertices)
        vertices.extend(corners)
        normals.extend([normal] * len(corners))
        for k in range(1, len(corners) - 1):
            indices.extend([start, start + k, start + k + 1])

    face(top, (0.0, 0.0, 1.0))
    face(bottom[::-1], (0.0, 0.0, -1.0))
    for i in range(3):
        j = (i + 1) % 3
        edge = np.subtract(base[j], base[i])
        normal = (float(edge[1]), float(-edge[0]), 0.0)
        length = math.hypot(*normal[:2])
        face([bottom[i], bottom[j], top[j], top[i]], (normal[0] / length, normal[1] / length, 0.0))
    return vertices, indices, normals


class Scene:
    """A world loaded into its own pybullet client, with a camera of `width` x `height` pixels."""

    def __init__(self, world: World, width: int = 160, height: int = 128) -> None:
        self.client = p.connect(p.DIRECT)
        # A scene dropped without close() still frees its client (each holds tens of MB).
        self._finalizer = weakref.finalize(self, _disconnect, self.client)
        self.width, self.height = width, height
        vfov = 2 * math.degrees(math.atan(math.tan(math.radians(CAMERA_HFOV / 2)) * height / width))
        self._projection = p.computeProjectionMatrixFOV(vfov, width / height, NEAR, FAR, physicsClientId=self.client)
        self.world = world
        self._solids: list[int] = []
        self._dirt: list[int] = []
        self._build_static(world)
        # The robot's footprint is a bare collision shape, never a body: pybullet draws a body without a
        # visual shape by its collision shape, so a body moved to each tested pose would show in the camera.
        self._probe = p.createCollisionShape(
            p.GEOM_CYLINDER, radius=ROBOT_RADIUS, height=ROBOT_HEIGHT, physicsClientId=self.client
        )
        self.set_dirt(world)

    def _body(self, collision: int, visual: int, position: tuple, yaw: float = 0.0) -> int:
        orientation = p.getQuaternionFromEuler([0, 0, yaw])
        return p.createMultiBody(0, collision, visual, position, orientation, physicsClientId=self.client)

    def _build_static(self, world: World) -> None:
        c = self.client
        half = world.size / 2
        with tempfile.TemporaryDirectory() as tmp:
            texture = p.loadTexture(str(_floor_texture(world, Path(tmp))), physicsClientId=c)
        quad = [(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)]
        floor = p.createVisualShape(
            p.GEOM_MESH,
            vertices=quad,
            indices=[0, 1, 2, 0, 2, 3],
            uvs=[(0, 0), (1, 0), (1, 1), (0, 1)],
            normals=[(0, 0, 1)] * 4,
            physicsClientId=c,
        )
        floor_body = self._body(-1, floor, (0, 0, 0))
        p.changeVisualShape(floor_body, -1, textureUniqueId=texture, physicsClientId=c)
        span = world.size + 2 * WALL_THICKNESS
        for x, y, lx, ly in [
            (half + WALL_THICKNESS / 2, 0, WALL_THICKNESS, span),
            (-half - WALL_THICKNESS / 2, 0, WALL_THICKNESS, span),
            (0, half + WALL_THICKNESS / 2, span, WALL_THICKNESS),
            (0, -half - WALL_THICKNESS / 2, span, WALL_THICKNESS),
        ]:
            extents = [lx / 2, ly / 2, WALL_HEIGHT / 2]
            self._solids.append(
                self._body(
                    p.createCollisionShape(p.GEOM_BOX, halfExtents=extents, physicsClientId=c),
                    p.createVisualShape(
                        p.GEOM_BOX, halfExtents=extents, rgbaColor=[*world.wall_color, 1.0], physicsClientId=c
                    ),
                    (x, y, WALL_HEIGHT / 2),
                )
            )
        for obstacle in world.obstacles:
            self._solids.append(self._obstacle(obstacle))
        boxes = [p.getAABB(body, physicsClientId=c) for body in self._solids]
        self._aabbs = np.array([[lo[0], lo[1], hi[0], hi[1]] for lo, hi in boxes])

    def _obstacle(self, o: Obstacle) -> int:
        c = self.client
        rgba = [*o.color, 1.0]
        if isinstance(o, Box):
            extents = [o.size[0] / 2, o.size[1] / 2, o.height / 2]
            return self._body(
                p.createCollisionShape(p.GEOM_BOX, halfExtents=extents, physicsClientId=c),
                p.createVisualShape(p.GEOM_BOX, halfExtents=extents, rgbaColor=rgba, physicsClientId=c),
                (o.x, o.y, o.height / 2),
                o.yaw,
            )
        if isinstance(o, Cylinder):
            return self._body(
                p.createCollisionShape(p.GEOM_CYLINDER, radius=o.radius, height=o.height, physicsClientId=c),
                p.createVisualShape(
                    p.GEOM_CYLINDER, radius=o.radius, length=o.height, rgbaColor=rgba, physicsClientId=c
                ),
                (o.x, o.y, o.height / 2),
            )
        vertices, indices, normals = _prism_mesh(o.side, o.yaw, o.height)
        return self._body(
            p.createCollisionShape(p.GEOM_MESH, vertices=vertices, physicsClientId=c),
            p.createVisualShape(
                p.GEOM_MESH, vertices=vertices, indices=indices, normals=normals, rgbaColor=rgba, physicsClientId=c
            ),
            (o.x, o.y, 0.0),
        )

    def set_dirt(self, world: World) -> None:
        """Replace the dirt tiles by those of `world` (same room and obstacles), all visible."""
        for body in self._dirt:
            p.removeBody(body, physicsClientId=self.client)
        self.world = world
        half = world.tile / 2 * 0.96
        visual = p.createVisualShape(
            p.GEOM_BOX, halfExtents=[half, half, 0.001], rgbaColor=DIRT_RGBA, physicsClientId=self.client
        )
        self._centers = world.dirt_centers
        self._dirt = [self._body(-1, visual, (x, y, 0.002)) for x, y in self._centers]

    def show_dirt(self, index: int, visible: bool) -> None:
        """Show or hide one dirt tile (a visited tile is hidden until the next reset)."""
        x, y = self._centers[index]
        p.resetBasePositionAndOrientation(
            self._dirt[index], [x, y, 0.002 if visible else _HIDDEN_Z], [0, 0, 0, 1], physicsClientId=self.client
        )

    def collides(self, x: float, y: float) -> bool:
        """Whether the robot's body at (x, y) touches a wall or an obstacle.

        Broad phase: the static 2-D bounding boxes of the solids; narrow phase: pybullet's closest points
        between the solid and the robot's collision shape placed at (x, y), which is no body in the scene,
        so nothing the camera renders depends on which poses were tested.
        """
        return any(self._closest(x, y, 0.0))

    def _closest(self, x: float, y: float, margin: float):
        """pybullet's closest points, solid by solid, between the robot at (x, y) and the solids whose
        bounding boxes come within `margin` of it (those within `margin` metres: distance <= margin)."""
        r = ROBOT_RADIUS + margin
        boxes = self._aabbs
        near = np.flatnonzero(
            (boxes[:, 0] < x + r) & (boxes[:, 2] > x - r) & (boxes[:, 1] < y + r) & (boxes[:, 3] > y - r)
        )
        where = [x, y, 0.01 + ROBOT_HEIGHT / 2]
        return (
            p.getClosestPoints(
                -1,
                self._solids[i],
                margin,
                collisionShapeA=self._probe,
                collisionShapePositionA=where,
                physicsClientId=self.client,
            )
            for i in near
        )

    def _last_free(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """The farthest collision-free point of the segment start -> end (start free, end blocked), by bisection
        to 5 mm."""
        lo, hi = 0.0, 1.0
        while (hi - lo) * float(np.hypot(*(end - start))) > SLIDE_TOLERANCE:
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if self.collides(*(start + mid * (end - start))) else (mid, hi)
        return start + lo * (end - start)

    def _normal(self, at: np.ndarray) -> np.ndarray | None:
        """The unit normal (x, y) of the nearest solid surface within 2 cm of the robot at `at`, pointing from
        the solid to the robot (pybullet's contactNormalOnB)."""
        points = [q for found in self._closest(float(at[0]), float(at[1]), 0.02) for q in found]
        if not points:
            return None
        normal = np.asarray(min(points, key=lambda q: q[8])[7][:2], float)  # (contactNormalOnB, distance)
        length = float(np.hypot(*normal))
        return normal / length if length > 1e-9 else None

    def slide(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Where the robot's centre ends when its step start -> end touches a solid: it drives up to the
        contact, then slides along the surface by what is left of the step (collide and slide, one bounce).

        The motion into the surface is removed and the tangential part kept, as a round base pushed
        obliquely into a wall scrapes along it in Gazebo; head-on it stays. A second contact (a corner)
        stops the slide where it touches.
        """
        start, end = np.asarray(start, float), np.asarray(end, float)
        touch = self._last_free(start, end)
        normal = self._normal(touch)
        rest = end - touch
        if normal is None or float(rest @ normal) >= 0.0:
            return touch
        slid = touch + rest - float(rest @ normal) * normal
        return self._last_free(touch, slid) if self.collides(*slid) else slid

    def render(self, pose: np.ndarray, depth: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """The camera's RGB image (H, W, 3) uint8 and, if asked, metric z-depth (H, W) float32 at a pose.

        Depth is 0 where the ray hits nothing (invalid, as a Kinect's NaN that Xie et al. zero).
        """
        x, y, yaw = (float(v) for v in pose)
        eye = [x, y, CAMERA_HEIGHT]
        target = [x + math.cos(yaw), y + math.sin(yaw), CAMERA_HEIGHT]
        view = p.computeViewMatrix(eye, target, [0, 0, 1], physicsClientId=self.client)
        _, _, rgba, buffer, _ = p.getCameraImage(
            self.width,
            self.height,
            view,
            self._projection,
            shadow=0,
            renderer=p.ER_TINY_RENDERER,
            flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.client,
        )
        rgb = cv2.cvtColor(np.asarray(rgba, np.uint8).reshape(self.height, self.width, 4), cv2.COLOR_RGBA2RGB)
        if not depth:
            return rgb, None
        buffer = np.asarray(buffer, np.float32).reshape(self.height, self.width)
        metric = FAR * NEAR / (FAR - (FAR - NEAR) * buffer)
        metric[buffer >= 1.0] = 0.0
        return rgb, metric

    def render_clean(self, pose: np.ndarray, visible: np.ndarray) -> np.ndarray:
        """The RGB image at a pose with every dirt tile hidden; `visible` is restored after."""
        for i in np.flatnonzero(visible):
            self.show_dirt(int(i), False)
        rgb, _ = self.render(pose, depth=False)
        for i in np.flatnonzero(visible):
            self.show_dirt(int(i), True)
        return rgb

    def close(self) -> None:
        self._finalizer()


def _disconnect(client: int) -> None:
    if p.isConnected(client):
        p.disconnect(client)
