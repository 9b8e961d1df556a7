"""Lawn or not lawn: ground points classed by their colour, in plain numpy (no rclpy).

The vegetation index is the excess green of Woebbecke et al. (1995) on chromatic coordinates,

    ExG = 2 g - r - b,   with r = R / (R + G + B), g = G / (R + G + B), b = B / (R + G + B),

which is near 0 for grey, brown and red ground (paving, soil, gravel, concrete) and 0.2-0.6 for
grass. Yellow has a high ExG too (pure yellow: 0.5), so green must also exceed red: a ground point
is lawn when ExG >= `lawn_index_min` (0.15), G >= `lawn_green_over_red` (1.10) x R, and R + G + B
>= `lawn_min_brightness` (below it, the chromatic coordinates of a dark pixel are noise). The
thresholds were chosen on the real photographs in test/data/real_scenes (test_lawn.py), the only
ones this project has: ExG's 1st percentile is 0.196 and 0.296 on the two grass regions, its 99th
percentile 0.099 on cobbles, 0.155 on paving, -0.002 on a concrete floor and 0.144 on a greyish
green table top; G / R's 1st percentile is 1.15 and 1.32 on the grass, its 99th 1.01 on a table lit
by a yellow projector pattern (the PCL stereo cloud), whose ExG reaches 0.45. Dry or shaded grass
is less green than these: a lower threshold keeps more of it as lawn (a missed lawn cell is left
uncut with `lawn_only`, a paving cell taken for lawn is only driven over).

A grid cell is lawn when at least `lawn_min_fraction` of its ground samples are lawn. The grid
is the obstacle grid's (same size, resolution and origin, base_link): 0 lawn, 100 ground that is
not lawn, -1 no ground seen.

The colour is read on about `lawn_samples` (30 000) pixels, every n-th row and column of an
organized cloud, n = round(sqrt(pixels / lawn_samples)): every 6th on HD720, every 10th on
HD2K, every 3rd on VGA, all of a 320 x 180 cloud. A 10 cm cell 3 m ahead of an HD720 ZED still
gets a dozen samples, and the classification costs about 1 ms a frame (one HD720 frame of the
synthetic bench scene, median of 40 runs) instead of the tens of milliseconds of a
full-resolution pass. Plain numpy: the samples are few, and the pipeline's compiled loops do not
carry colour.
"""

from dataclasses import dataclass

import numpy as np

from ccpp_common.parameters import parameter
from ccpp_perception.cloud_fields import unpack_bgr

LAWN, NOT_LAWN, UNSEEN = 0, 100, -1


@dataclass
class LawnConfig:
    """Parameters of the lawn classification (perception_node declares them)."""

    classify_lawn: bool = parameter(
        True, 'class ground points as lawn or not from the cloud rgb, and publish the lawn grid')
    lawn_index_min: float = parameter(
        0.15, 'lowest excess green 2g - r - b (chromatic coordinates) of a lawn point', -1.0,
        2.0)
    lawn_green_over_red: float = parameter(
        1.10, 'the green of a lawn point must be at least this times its red (yellow is not '
        'lawn)',
        0.0, 10.0)
    lawn_min_brightness: int = parameter(
        60, 'R + G + B below this (0-765): too dark to tell, not lawn', 0, 765)
    lawn_min_fraction: float = parameter(
        0.5, 'share of the ground samples of a cell that must be lawn for a lawn cell', 0.0, 1.0)
    lawn_samples: int = parameter(
        30000, 'pixels whose colour is read, about: every n-th row and column of an organized '
        'cloud, n = round(sqrt(pixels / lawn_samples))', 100, 10000000)


def lawn_pixels(bgr: np.ndarray, config: LawnConfig) -> np.ndarray:
    """Return which pixels of (..., 3) B, G, R bytes are lawn."""
    b, g, r = (bgr[..., i].astype(np.float32) for i in range(3))
    total = b + g + r
    # ExG >= t on chromatic coordinates is 2G - R - B >= t (R + G + B): no division.
    return ((total >= config.lawn_min_brightness) & (g >= config.lawn_green_over_red * r)
            & (2.0 * g - r - b >= config.lawn_index_min * total))


@dataclass
class LawnResult:
    """The lawn grid, and the sampled points of each class on demand (base_link, (N, 3))."""

    grid: np.ndarray
    base: np.ndarray
    lawn: np.ndarray
    ground: np.ndarray
    obstacle: np.ndarray

    @property
    def lawn_points(self) -> np.ndarray:
        return self.base[self.lawn]

    @property
    def other_ground_points(self) -> np.ndarray:
        return self.base[self.ground & ~self.lawn]

    @property
    def obstacle_points(self) -> np.ndarray:
        return self.base[self.obstacle]


def classify_lawn(points: np.ndarray, colours: np.ndarray, plane: np.ndarray, pipeline,
                  config: LawnConfig) -> LawnResult:
    """Class the ground of a cloud as lawn or not; return the lawn grid and class points.

    `points` are (H, W, 3) or (N, 3) camera-frame x, y, z; `colours` the matching packed rgb
    floats (H, W) or (N,); `plane` the ground plane in base_link that `pipeline` (an
    ObstacleGridPipeline) fitted to the same cloud, whose mounting, range limits, heights and
    grid this uses.
    """
    c = pipeline.config
    pixels = points.shape[0] * points.shape[1] if points.ndim == 3 else len(points)
    stride = max(1, int(round(np.sqrt(pixels / config.lawn_samples))))
    if points.ndim == 3:
        points, colours = points[::stride, ::stride], colours[::stride, ::stride]
    else:
        points, colours = points[::stride * stride], colours[::stride * stride]  # as many
    xyz = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    words = np.asarray(colours).reshape(-1)
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    squared = x * x + y * y + z * z  # column by column: a third of the time of a sum over axis 1
    # No compaction: NaN and out-of-range points fail every test below (each copy of the
    # samples costs more than the tests on all of them).
    keep = (squared >= c.min_range ** 2) & (squared <= c.max_range ** 2)  # NaN is never kept
    base = xyz @ pipeline.rotation.T.astype(np.float32) + pipeline.translation.astype(np.float32)
    height = base @ np.asarray(plane[:3], dtype=np.float32) + np.float32(plane[3])
    half = np.float32(c.grid_size / 2)
    scale = np.float32(1.0 / c.grid_resolution)
    u, v = (base[:, 0] + half) * scale, (base[:, 1] + half) * scale
    cells = pipeline.cells
    inside = keep & (u >= 0) & (u < cells) & (v >= 0) & (v < cells)
    ground = inside & (np.abs(height) <= c.ground_tolerance)
    obstacle = inside & (height > c.obstacle_min_height) & (height <= c.obstacle_max_height)
    lawn = np.zeros(len(base), dtype=bool)
    lawn[ground] = lawn_pixels(unpack_bgr(words[ground]), config)
    # Truncation is floor here: u and v of the ground are non-negative.
    flat = v[ground].astype(np.int64) * cells + u[ground].astype(np.int64)
    samples = np.bincount(flat, minlength=cells * cells)
    lawn_samples = np.bincount(flat, weights=lawn[ground], minlength=cells * cells)
    grid = np.full(cells * cells, UNSEEN, dtype=np.int8)
    seen = samples > 0
    grid[seen] = np.where(lawn_samples[seen] >= config.lawn_min_fraction * samples[seen], LAWN,
                          NOT_LAWN)
    return LawnResult(grid.reshape(cells, cells), base, lawn, ground, obstacle)
