"""Synthetic ZED clouds: a pinhole camera ray-cast against flat ground and box obstacles.

The cloud is organized (rows x cols x 4 float32: x, y, z, rgb) in the ZED wrapper's REP-103
camera frame (x forward, y left, z up), with NaN where stereo finds nothing, depth noise growing
with range, and sparse outliers (flying pixels), as a real ZED cloud has. Points carry colour:
the ground is grass except on `paving` rectangles (grey), the boxes are bark brown, each with a
fixed 10 cm texture so that the colour needs no random draw (the depth noise of a seed stays as
it was before colour).
"""

from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np

from ccpp_perception.cloud_fields import pack_bgr
from ccpp_perception.pipeline import CameraMount

# An obstacle: axis-aligned box in base_link (x_min, x_max, y_min, y_max, height), metres.
Box = Tuple[float, float, float, float, float]
# Ground that is not lawn (a path, a patio): a rectangle (x_min, x_max, y_min, y_max), metres.
Patch = Tuple[float, float, float, float]

# B, G, R bytes: mown grass, grey paving, bark (real-photograph values, test_lawn.py's regions).
GRASS_BGR, PAVING_BGR, BARK_BGR = (50, 140, 75), (125, 128, 130), (45, 65, 95)


@dataclass
class ZedCamera:
    """Pinhole intrinsics of the ZED's left camera at a resolution (HD720 by default)."""

    width: int = 1280
    height: int = 720
    fx: float = 700.0
    fy: float = 700.0
    max_range: float = 12.0
    mount: CameraMount = field(default_factory=CameraMount)

    @property
    def cx(self) -> float:
        return (self.width - 1) / 2.0

    @property
    def cy(self) -> float:
        return (self.height - 1) / 2.0


def render_cloud(camera: ZedCamera, boxes: Sequence[Box] = (), rng: Optional[np.random.Generator]
                 = None, nan_fraction: float = 0.1, outlier_fraction: float = 0.002,
                 depth_noise: float = 0.005,
                 robot_pose: Tuple[float, float, float] = (0.0, 0.0, 0.0),
                 paving: Sequence[Patch] = ()) -> np.ndarray:
    """Ray-cast the ground plane z = 0 and `boxes`; return (height, width, 4) float32 points.

    Boxes are axis-aligned in the world frame, in which the robot stands at `robot_pose`
    (x, y, yaw); with the default pose the world frame is base_link. depth_noise is the standard
    deviation at 1 m; it grows with the square of the range. Boxes beyond the camera's range are
    skipped.
    """
    rng = rng or np.random.default_rng(0)
    v, u = np.mgrid[0:camera.height, 0:camera.width].astype(np.float64)
    rays_camera = np.stack([np.ones_like(u), -(u - camera.cx) / camera.fx,
                            -(v - camera.cy) / camera.fy], axis=-1)
    rays_camera /= np.linalg.norm(rays_camera, axis=-1, keepdims=True)
    x, y, yaw = robot_pose
    turn = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0],
                     [0.0, 0.0, 1.0]])
    rotation = turn @ camera.mount.rotation()
    origin = turn @ camera.mount.translation() + np.array([x, y, 0.0])
    rays = rays_camera @ rotation.T
    hit = np.full(rays.shape[:2], np.inf)
    with np.errstate(divide='ignore', invalid='ignore'):
        ground = -origin[2] / rays[..., 2]
    hit = np.where((rays[..., 2] < 0) & (ground > 0), ground, hit)
    for x0, x1, y0, y1, top in boxes:
        low, high = np.array([x0, y0, 0.0]), np.array([x1, y1, top])
        if np.linalg.norm(np.clip(origin, low, high) - origin) > camera.max_range:
            continue
        with np.errstate(divide='ignore', invalid='ignore'):
            t_low = (low - origin) / rays
            t_high = (high - origin) / rays
        near = np.nanmax(np.minimum(t_low, t_high), axis=-1)
        far = np.nanmin(np.maximum(t_low, t_high), axis=-1)
        entering = (near <= far) & (near > 0)
        hit = np.where(entering & (near < hit), near, hit)
    depth = hit * (1.0 + rng.normal(0.0, depth_noise, hit.shape) * np.minimum(hit, 50.0))
    outliers = rng.random(hit.shape) < outlier_fraction
    depth = np.where(outliers, rng.uniform(0.5, camera.max_range, hit.shape), depth)
    depth = np.where((depth > camera.max_range) | (rng.random(hit.shape) < nan_fraction),
                     np.nan, depth)
    cloud = np.empty((camera.height, camera.width, 4), dtype=np.float32)
    cloud[..., :3] = rays_camera * depth[..., None]
    cloud[..., 3] = surface_colours(origin, rays, hit, ground, paving)
    return cloud


def surface_colours(origin: np.ndarray, rays: np.ndarray, hit: np.ndarray, ground: np.ndarray,
                    paving: Sequence[Patch]) -> np.ndarray:
    """Return the packed rgb (float32 bits 0x00RRGGBB, as the ZED's) of each pixel's surface."""
    with np.errstate(invalid='ignore'):
        points = origin + rays * np.where(np.isfinite(hit), hit, 0.0)[..., None]
    on_ground = np.isfinite(hit) & (hit == ground)
    bgr = np.empty(hit.shape + (3,), dtype=np.float32)
    bgr[:] = BARK_BGR
    bgr[on_ground] = GRASS_BGR
    for x0, x1, y0, y1 in paving:
        inside = on_ground & (points[..., 0] >= x0) & (points[..., 0] < x1) & (
            points[..., 1] >= y0) & (points[..., 1] < y1)
        bgr[inside] = PAVING_BGR
    # A fixed texture, +-15 % brightness in 10 cm squares, from the surface point alone.
    squares = np.floor(points[..., 0] * 10) * 7 + np.floor(points[..., 1] * 10) * 13 + np.floor(
        points[..., 2] * 10) * 3
    bgr *= (0.85 + 0.3 * ((squares % 11) / 10.0))[..., None]
    return pack_bgr(np.clip(bgr, 0, 255))


def garden_boxes() -> List[Box]:
    """Return a few lawn obstacles in front of the robot: a tree trunk, a bed, a wall, a stone."""
    return [(2.0, 2.3, -0.15, 0.15, 1.5),
            (3.0, 3.8, 1.0, 2.0, 0.3),
            (4.5, 4.7, -2.5, -0.5, 1.0),
            (1.5, 1.7, -1.2, -1.0, 0.15)]
