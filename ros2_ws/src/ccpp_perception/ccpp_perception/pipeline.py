"""ZED point cloud -> robot-centred occupancy grid, in plain numpy (no rclpy).

Stages, each timed: invalid-point removal and pixel-stride down-sampling of organized clouds,
the camera-to-base_link transform and range limits, a voxel grid, statistical outlier removal,
RANSAC ground estimation with a tilt limit (falling back to the mounting's ground plane), and
classification into ground and obstacles projected onto the grid.

The voxel grid and the outlier statistic use dense numpy arrays over the grid's footprint rather
than open3d's voxel_down_sample and remove_statistical_outlier (k-d tree): the open3d path costs
about 270 ms per HD720 frame on one core, this one a few tens of milliseconds (see the README's
perception benchmark).
"""

from dataclasses import dataclass, field
import math
import time
from typing import Dict, Optional, Tuple

import numpy as np

OBSTACLE, GROUND, UNSEEN = 100, 0, -1


def setting(default, description: str):
    """Declare a pipeline setting with the description the node's parameter carries."""
    return field(default=default, metadata={'description': description})


@dataclass
class CameraMount:
    """Pose of the camera frame (REP-103: x forward, y left, z up) in base_link: metres, radians.

    Defaults: a ZED on the reference lawnmower, 0.25 m ahead of the axle centre, 0.45 m above the
    ground, pitched 0.35 rad (20 degrees) down.
    """

    x: float = 0.25
    y: float = 0.0
    z: float = 0.45
    roll: float = 0.0
    pitch: float = 0.35
    yaw: float = 0.0

    def rotation(self) -> np.ndarray:
        """Return the camera-to-base_link rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        return rz @ ry @ rx

    def translation(self) -> np.ndarray:
        """Return the camera origin in base_link."""
        return np.array([self.x, self.y, self.z])


@dataclass
class PipelineConfig:
    """Parameters of the cloud-to-grid pipeline (metres unless said otherwise)."""

    mount: CameraMount = field(default_factory=CameraMount)
    min_range: float = setting(0.3, 'Points nearer to the camera than this are dropped.')
    max_range: float = setting(8.0, 'Points farther from the camera than this are dropped.')
    pixel_stride: int = setting(
        1, 'Keep every n-th row and column of an organized cloud (1 keeps all).')
    voxel_size: float = setting(0.05, 'Edge of the voxel grid cells.')
    outlier_neighbours: int = setting(
        8, 'k of the statistical outlier removal (neighbours per point).')
    outlier_std_ratio: float = setting(
        1.0, 'A point is an outlier when its mean neighbour distance exceeds mean + ratio x std.')
    ground_threshold: float = setting(0.04, 'RANSAC inlier distance to the ground plane.')
    ground_max_tilt: float = setting(
        0.35, 'Largest angle (rad) between the ground normal and base_link z.')
    ground_search_height: float = setting(
        0.25, 'Only points within this height of the mounting ground plane are ground candidates.')
    ground_min_voxels: int = setting(
        150, 'Fewer ground inliers than this: use the mounting ground plane (z = 0 in base_link).')
    ransac_iterations: int = setting(64, 'Plane hypotheses tried by RANSAC.')
    ground_tolerance: float = setting(0.05,
                                      'Points within this height of the ground plane are ground.')
    obstacle_min_height: float = setting(
        0.08, 'Points higher than this above the ground (and not above max) are obstacles.')
    obstacle_max_height: float = setting(
        0.6, 'The robot height: points above it do not block the robot.')
    grid_resolution: float = setting(0.1, 'Edge of an occupancy grid cell.')
    grid_size: float = setting(8.0, 'Side of the square grid, centred on base_link.')
    seed: int = setting(0, 'Seed of the RANSAC sampler (repeatable grids).')


@dataclass
class GridResult:
    """The grid (row = y index from -size/2, col = x index, as OccupancyGrid data), and more."""

    grid: np.ndarray
    ground_plane: np.ndarray
    ground_source: str
    obstacle_points: np.ndarray
    stage_seconds: Dict[str, float]


class ObstacleGridPipeline:
    """Turn (H, W, 3) or (N, 3) camera-frame points into an occupancy grid in base_link."""

    def __init__(self, config: Optional[PipelineConfig] = None) -> None:
        self.config = config or PipelineConfig()
        c = self.config
        self.rotation = c.mount.rotation().astype(np.float32)
        self.translation = c.mount.translation().astype(np.float32)
        self.cells = int(round(c.grid_size / c.grid_resolution))
        half = c.grid_size / 2.0
        # The mounting's ground plane z = 0 lies at the centre of a voxel layer, not on a
        # boundary: ground voxels then sit at z = 0 instead of flipping between -/+ half a voxel.
        below = (math.ceil((c.ground_search_height + 0.5) / c.voxel_size) + 0.5) * c.voxel_size
        self.low = np.array([-half, -half, -below], dtype=np.float32)
        top = max(c.obstacle_max_height, c.ground_search_height) + 0.5
        self.shape = np.ceil((np.array([half, half, top]) - self.low) / c.voxel_size).astype(
            np.int64)
        self.rng = np.random.default_rng(c.seed)
        self._scratch = np.zeros(int(np.prod(self.shape)), dtype=bool)
        nx, ny, _ = self.shape
        reach = 2
        self._pad = int(reach * (nx * ny + nx + 1))
        self._padded_scratch = np.zeros(self._scratch.size + 2 * self._pad, dtype=bool)
        offsets = [(dx * dx + dy * dy + dz * dz, (dz * ny + dy) * nx + dx)
                   for dz in range(-reach, reach + 1) for dy in range(-reach, reach + 1)
                   for dx in range(-reach, reach + 1) if (dx, dy, dz) != (0, 0, 0)]
        self._offsets = [(flat, math.sqrt(squared)) for squared, flat in sorted(offsets)]

    def process(self, points: np.ndarray) -> GridResult:
        """Run every stage on one cloud and return the grid with per-stage times."""
        c = self.config
        times: Dict[str, float] = {}
        clock = time.perf_counter()

        def lap(stage: str) -> None:
            nonlocal clock
            now = time.perf_counter()
            times[stage] = now - clock
            clock = now

        if points.ndim == 3 and c.pixel_stride > 1:
            points = points[::c.pixel_stride, ::c.pixel_stride]
        # Column by column: on strided views this is several times faster than (N, 3) math.
        # NaN points fail both range comparisons, so one mask removes invalid and out-of-range
        # points in a single pass.
        x, y, z = (points[..., axis].ravel() for axis in range(3))
        with np.errstate(invalid='ignore'):
            squared_range = x * x + y * y + z * z
            keep = (squared_range >= c.min_range ** 2) & (squared_range <= c.max_range ** 2)
        x, y, z = x[keep], y[keep], z[keep]
        lap('invalid_and_range')

        r, t = self.rotation, self.translation
        base = [r[i, 0] * x + r[i, 1] * y + r[i, 2] * z + t[i] for i in range(3)]
        lap('transform')

        voxels = self.voxelize(base)
        lap('voxel_grid')

        voxels = self.remove_outliers(voxels)
        lap('outlier_removal')

        centres = (voxels_to_index(voxels, self.shape) + 0.5) * c.voxel_size + self.low
        plane, source = self.fit_ground(centres)
        lap('ground')

        grid, obstacles = self.project(centres, plane)
        lap('projection')
        return GridResult(grid, plane, source, obstacles, times)

    def voxelize(self, base) -> np.ndarray:
        """Return the sorted flat indices of the occupied voxels (the grid's footprint only)."""
        inverse = 1.0 / self.config.voxel_size
        index = [((axis - low) * inverse) for axis, low in zip(base, self.low)]
        inside = np.ones(len(index[0]), dtype=bool)
        for axis, size in zip(index, self.shape):
            inside &= (axis >= 0) & (axis < size)
        ix, iy, iz = (axis[inside].astype(np.int64) for axis in index)
        flat = (iz * self.shape[1] + iy) * self.shape[0] + ix
        # A scratch array over the whole voxel grid, cleared after use instead of reallocated.
        self._scratch[flat] = True
        voxels = np.flatnonzero(self._scratch)
        self._scratch[voxels] = False
        return voxels

    def remove_outliers(self, voxels: np.ndarray) -> np.ndarray:
        """Statistical outlier removal over the occupied voxels, with PCL's rule.

        PCL's StatisticalOutlierRemoval keeps a point whose mean distance to its k nearest
        neighbours is at most mean + std_ratio x std over the cloud. On the voxel lattice the k
        nearest neighbours are found exactly by visiting the offsets of a 5 x 5 x 5 block in order
        of distance, for the voxels that still lack neighbours; a neighbour beyond the block
        counts at the block's reach (3 voxel edges).
        """
        c = self.config
        k = c.outlier_neighbours
        if len(voxels) == 0:
            return voxels
        occupied = self._padded_scratch
        padded = voxels + self._pad
        occupied[padded] = True
        count = np.zeros(len(voxels), dtype=np.int32)
        total = np.zeros(len(voxels), dtype=np.float32)
        active = np.arange(len(voxels))
        for offset, distance in self._offsets:
            hit = occupied[padded[active] + offset]
            count[active] += hit
            total[active] += distance * hit
            finished = count[active] >= k
            if finished.any():
                active = active[~finished]
                if len(active) == 0:
                    break
        occupied[padded] = False
        # One offset adds at most one neighbour and finished voxels stop, so count <= k.
        total += (k - count) * 3.0
        mean_distance = total / k
        limit = mean_distance.mean() + c.outlier_std_ratio * mean_distance.std()
        return voxels[mean_distance <= limit]

    def fit_ground(self, centres: np.ndarray) -> Tuple[np.ndarray, str]:
        """Return the ground plane (a, b, c, d with a x + b y + c z + d = 0, c > 0) and its source.

        RANSAC over the points near the mounting's ground plane, keeping only planes whose normal
        lies within ground_max_tilt of z; too few inliers: the mounting's plane z = 0.
        """
        c = self.config
        mounting = np.array([0.0, 0.0, 1.0, 0.0])
        candidates = centres[np.abs(centres[:, 2]) <= c.ground_search_height]
        if len(candidates) < max(3, c.ground_min_voxels):
            return mounting, 'mounting'
        sample = candidates[self.rng.choice(len(candidates), min(len(candidates), 2000),
                                            replace=False)]
        triples = sample[self.rng.integers(0, len(sample), size=(c.ransac_iterations, 3))]
        normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
        norms = np.linalg.norm(normals, axis=1)
        valid = norms > 1e-9
        normals[valid] /= norms[valid, None]
        normals *= np.sign(normals[:, 2:3] + 1e-12)
        valid &= normals[:, 2] >= math.cos(c.ground_max_tilt)
        if not valid.any():
            return mounting, 'mounting'
        normals, triples = normals[valid], triples[valid]
        offsets = -np.einsum('ij,ij->i', normals, triples[:, 0])
        distances = np.abs(sample @ normals.T + offsets)
        inliers = (distances <= c.ground_threshold).sum(axis=0)
        best = int(np.argmax(inliers))
        plane = np.append(normals[best], offsets[best])
        members = candidates[np.abs(candidates @ plane[:3] + plane[3]) <= c.ground_threshold]
        if len(members) < c.ground_min_voxels:
            return mounting, 'mounting'
        centre = members.mean(axis=0)
        _, _, vt = np.linalg.svd(members - centre, full_matrices=False)
        normal = vt[2] * np.sign(vt[2, 2])
        if normal[2] < math.cos(c.ground_max_tilt):
            return mounting, 'mounting'
        return np.append(normal, -normal @ centre), 'ransac'

    def project(self, centres: np.ndarray, plane: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Classify points by height above the plane and project them onto the grid."""
        c = self.config
        height = centres @ plane[:3] + plane[3]
        ground = np.abs(height) <= c.ground_tolerance
        obstacle = (height > c.obstacle_min_height) & (height <= c.obstacle_max_height)
        cols = np.floor((centres[:, 0] + c.grid_size / 2) / c.grid_resolution).astype(np.int64)
        rows = np.floor((centres[:, 1] + c.grid_size / 2) / c.grid_resolution).astype(np.int64)
        inside = (rows >= 0) & (rows < self.cells) & (cols >= 0) & (cols < self.cells)
        grid = np.full((self.cells, self.cells), UNSEEN, dtype=np.int8)
        keep = inside & ground
        grid[rows[keep], cols[keep]] = GROUND
        keep = inside & obstacle
        grid[rows[keep], cols[keep]] = OBSTACLE
        return grid, centres[obstacle]


def voxels_to_index(voxels: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Return the (x, y, z) voxel indices of flat voxel indices."""
    nx, ny, _ = shape
    return np.stack([voxels % nx, (voxels // nx) % ny, voxels // (nx * ny)], axis=1)
