"""ZED point cloud -> robot-centred occupancy grid, in plain numpy (no rclpy).

Stages, each timed:

1. ``crop``: invalid-point removal, range limits, the camera-to-base_link transform and the crop
   to the grid's box (its footprint, from below the ground search band to above the robot), with
   pixel-stride down-sampling of organized clouds;
2. ``voxel_grid``: one centroid per occupied voxel, the voxel lattice anchored half a voxel below
   the cropped cloud's smallest corner as open3d's voxel_down_sample anchors it;
3. ``outlier_removal``: PCL's StatisticalOutlierRemoval rule on the centroids, with exact k nearest
   neighbours searched on the voxel lattice (larger buckets for the isolated ones); a voxel
   holding at least ``outlier_keep_points`` points is kept whatever its neighbours: a flying
   pixel is one point, while a chair leg or a wheel's rim seen by the camera is many pixels in
   the same voxel with few voxels around it, the very shape the rule deletes;
4. ``ground``: RANSAC plane fit with a tilt limit, falling back to the mounting's ground plane;
5. ``projection``: classification into ground and obstacles by height, projected onto the grid;
   an obstacle cell needs ``obstacle_min_points`` points in its obstacle voxels.

Stages 1 to 3 and RANSAC's scoring are loops compiled with numba (ccpp_perception.voxels): as
numpy expressions over the 0.9 M points of an HD720 cloud the first two took twice the frame
budget; open3d's own calls are several times slower than this pipeline (docs/benchmark.md,
section 3).
"""

from dataclasses import dataclass, field
import math
import time
from typing import Dict, Optional, Tuple

import numpy as np

from ccpp_common.parameters import parameter
from ccpp_perception.voxels import (count_inliers, crop_packed_points, crop_points,
                                    lattice_mean_neighbour_distance, mean_neighbour_distance,
                                    release, voxel_centroids)

OBSTACLE, GROUND, UNSEEN = 100, 0, -1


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

    @classmethod
    def from_pose(cls, rotation: np.ndarray, translation: np.ndarray) -> 'CameraMount':
        """Return the mounting of a camera pose in base_link (the inverse of rotation())."""
        from scipy.spatial.transform import Rotation
        yaw, pitch, roll = Rotation.from_matrix(rotation).as_euler('ZYX')
        return cls(float(translation[0]), float(translation[1]), float(translation[2]),
                   float(roll), float(pitch), float(yaw))


@dataclass
class PipelineConfig:
    """Parameters of the cloud-to-grid pipeline (metres unless said otherwise)."""

    mount: CameraMount = field(default_factory=CameraMount)
    min_range: float = parameter(0.3, 'Points nearer to the camera than this are dropped.')
    max_range: float = parameter(8.0, 'Points farther from the camera than this are dropped.')
    pixel_stride: int = parameter(
        1, 'Keep every n-th row and column of an organized cloud (1 keeps all).')
    voxel_size: float = parameter(0.05, 'Edge of the voxel grid cells.')
    outlier_neighbours: int = parameter(
        8, 'k of the statistical outlier removal (neighbours per point).')
    outlier_std_ratio: float = parameter(
        1.0, 'A point is an outlier when its mean neighbour distance exceeds mean + ratio x std.')
    outlier_keep_points: int = parameter(
        4, 'A voxel of at least this many points is never an outlier (0: the PCL rule alone).')
    ground_threshold: float = parameter(0.04, 'RANSAC inlier distance to the ground plane.')
    ground_max_tilt: float = parameter(
        0.35, 'Largest angle (rad) between the ground normal and base_link z.')
    ground_search_height: float = parameter(
        0.25, 'Only points within this height of the mounting ground plane are ground candidates.')
    ground_min_voxels: int = parameter(
        150, 'Fewer ground inliers than this: use the mounting ground plane (z = 0 in base_link).')
    ransac_iterations: int = parameter(64, 'Plane hypotheses tried by RANSAC.')
    ground_tolerance: float = parameter(
        0.05, 'Points within this height of the ground plane are ground.')
    obstacle_min_height: float = parameter(
        0.08, 'Points higher than this above the ground (and not above max) are obstacles.')
    obstacle_max_height: float = parameter(
        0.6, 'The robot height: points above it do not block the robot.')
    obstacle_min_points: int = parameter(
        3, 'Points (before the voxel grid) an obstacle cell needs in its obstacle voxels.')
    grid_resolution: float = parameter(0.1, 'Edge of an occupancy grid cell.')
    grid_size: float = parameter(8.0, 'Side of the square grid, centred on base_link.')
    seed: int = parameter(0, 'Seed of the RANSAC sampler (repeatable grids).')


def crop_box(config: 'PipelineConfig') -> Tuple[np.ndarray, np.ndarray]:
    """Return (low, high) corners in base_link of the box the pipeline keeps points in.

    The grid's footprint, from well below the ground search band to above the robot.
    """
    half = config.grid_size / 2.0
    below = config.ground_search_height + 0.5
    above = max(config.obstacle_max_height, config.ground_search_height) + 0.5
    return np.array([-half, -half, -below]), np.array([half, half, above])


@dataclass
class GridResult:
    """The grid (row = y index from -size/2, col = x index, as OccupancyGrid data), and more."""

    grid: np.ndarray
    ground_plane: np.ndarray
    ground_source: str
    obstacle_points: np.ndarray
    'Centroids of the obstacle voxels (M, 3), the cells with too few points included.'
    stage_seconds: Dict[str, float]


class ObstacleGridPipeline:
    """Turn (H, W, 3) or (N, 3) camera-frame points into an occupancy grid in base_link."""

    def __init__(self, config: Optional[PipelineConfig] = None) -> None:
        self.config = config or PipelineConfig()
        c = self.config
        self.rotation = c.mount.rotation()
        self.translation = c.mount.translation()
        self.cells = int(round(c.grid_size / c.grid_resolution))
        self.low, self.high = crop_box(c)
        # Scratch for the voxel grid, reused every frame: the lattice may start up to half a
        # voxel below the box, so it has two voxels to spare per axis.
        self.max_dims = (np.ceil((self.high - self.low) / c.voxel_size) + 2).astype(np.int64)
        self._slots = np.full(int(np.prod(self.max_dims)), -1, dtype=np.int32)
        # Per-voxel buffers, grown to the largest cloud seen (a cloud of N points fills at most
        # N voxels).
        self._sums = np.empty((0, 3))
        self._counts = np.empty(0, dtype=np.int64)
        self._cells = np.empty(0, dtype=np.int64)
        self._dims = self.max_dims
        self._anchor = self.low
        self.rng = np.random.default_rng(c.seed)
        self._used = 0
        self._cropped = np.empty((0, 3))
        self._packed_base = np.empty((3, 0), dtype=np.float32)
        self._packed_kept = np.empty(0, dtype=np.bool_)
        self._packed_cropped = np.empty((0, 3), dtype=np.float32)

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the loops now rather than on the first cloud."""
        state = self.rng.bit_generator.state
        xs, ys = np.meshgrid(np.linspace(1.0, 2.0, 8), np.linspace(-0.5, 0.5, 8))
        ground = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)  # in base_link
        # x, y, z views into a 16-byte point, as cloud_fields.xyz_view returns them.
        camera = np.zeros((8, 8, 4), dtype=np.float32)
        camera[..., :3] = (ground - self.translation) @ self.rotation
        camera.setflags(write=False)  # as the received bytes are
        self.process(camera[..., :3])
        self.process(camera.reshape(-1, 4)[:, :3])
        # Every other layout xyz_view returns compiles its own loops: x, y, z packed without
        # padding (point_step 12) and with other padding (point_step 20), organized or not.
        for step in (3, 5):
            other = np.zeros((8, 8, step), dtype=np.float32)
            other[..., :3] = camera[..., :3]
            other.setflags(write=False)
            self.process(other[..., :3])
            self.process(other.reshape(-1, step)[:, :3])
        # Loops a small flat cloud does not reach: RANSAC scoring, the isolated-point search.
        points = ground.reshape(-1, 3)
        count_inliers(points, np.array([[0.0, 0.0, 1.0]]), np.zeros(1), 0.01)
        mean_neighbour_distance(points, np.flatnonzero(points[:, 0] > 0), 8, 1.0, -1)
        self.rng.bit_generator.state = state

    def process(self, points: np.ndarray) -> GridResult:
        """Run every stage on one cloud and return the grid with per-stage times."""
        times: Dict[str, float] = {}
        clock = time.perf_counter()

        def lap(stage: str) -> None:
            nonlocal clock
            now = time.perf_counter()
            times[stage] = now - clock
            clock = now

        cropped, bound = self.crop(points)
        lap('crop')

        centroids = self.voxelize(cropped, bound)
        counts = self._counts[:len(centroids)]  # scratch, read before the next cloud
        lap('voxel_grid')

        kept = self.remove_outliers(centroids, counts)
        centroids, counts = centroids[kept], counts[kept]
        lap('outlier_removal')

        plane, source = self.fit_ground(centroids)
        lap('ground')

        grid, obstacles = self.project(centroids, plane, counts)
        lap('projection')
        return GridResult(grid, plane, source, obstacles, times)

    def crop(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the points kept by range limits and the crop box, in base_link (N, 3).

        Also returns their smallest corner (x, y, z minima; infinite when none is kept).
        """
        c = self.config
        organized = points if points.ndim == 3 else points.reshape(1, -1, 3)
        stride = max(1, int(c.pixel_stride)) if points.ndim == 3 else 1
        size = organized.shape[0] * organized.shape[1]
        packed = packed_view(organized) if stride == 1 else None
        if packed is not None:
            # float32 in, float32 out: half the memory traffic of the next pass.
            if self._packed_base.shape[1] < size:
                self._packed_base = np.empty((3, size), dtype=np.float32)
                self._packed_kept = np.empty(size, dtype=np.bool_)
                self._packed_cropped = np.empty((size, 3), dtype=np.float32)
            count, *bound = crop_packed_points(
                packed, size, c.min_range, c.max_range, self.rotation, self.translation,
                self.low, self.high, self._packed_base, self._packed_kept, self._packed_cropped)
            return self._packed_cropped[:count], np.array(bound)
        if len(self._cropped) < size:
            self._cropped = np.empty((size, 3))
        count, *bound = crop_points(organized, stride, c.min_range, c.max_range, self.rotation,
                                    self.translation, self.low, self.high, self._cropped)
        return self._cropped[:count], np.array(bound)

    def voxelize(self, cropped: np.ndarray, bound: Optional[np.ndarray] = None) -> np.ndarray:
        """Return the centroid (V, 3) of the points of every occupied voxel.

        The lattice is anchored half a voxel below `bound`, the smallest corner of `cropped`
        (crop returns it), as open3d's voxel_down_sample anchors it; it stays marked in the
        scratch array for remove_outliers, which clears it.
        """
        c = self.config
        self._used = 0
        if len(cropped) == 0:
            return np.zeros((0, 3))
        bound = cropped.min(axis=0) if bound is None else bound
        if len(self._sums) < len(cropped):
            size = min(len(cropped), len(self._slots))
            self._sums = np.empty((size, 3))
            self._counts = np.empty(size, dtype=np.int64)
            self._cells = np.empty(size, dtype=np.int64)
        anchor = bound - 0.5 * c.voxel_size  # as open3d's voxel_down_sample
        self._anchor = anchor
        self._dims = np.minimum(
            np.floor((self.high - anchor) / c.voxel_size).astype(np.int64) + 1, self.max_dims)
        self._used = voxel_centroids(cropped, anchor, c.voxel_size, self._dims, self._slots,
                                     self._sums, self._counts, self._cells)
        return self._sums[:self._used] / self._counts[:self._used, None]

    def remove_outliers(self, centroids: np.ndarray,
                        counts: Optional[np.ndarray] = None) -> np.ndarray:
        """Return which of the centroids voxelize returned are kept (a boolean mask).

        PCL's StatisticalOutlierRemoval keeps a point whose mean distance to its k nearest
        neighbours (itself excluded) is at most mean + std_ratio x std of that distance over the
        cloud (sample standard deviation). Clouds of k points or fewer are kept whole. With the
        voxels' point `counts`, a voxel of outlier_keep_points points or more is kept too.
        """
        c = self.config
        mean_distance = self.mean_neighbour_distances(centroids)
        if mean_distance is None:
            return np.ones(len(centroids), dtype=bool)
        limit = mean_distance.mean() + c.outlier_std_ratio * mean_distance.std(ddof=1)
        kept = mean_distance <= limit
        if counts is not None and c.outlier_keep_points > 0:
            kept |= counts >= c.outlier_keep_points
        return kept

    def mean_neighbour_distances(self, centroids: np.ndarray) -> Optional[np.ndarray]:
        """Return each centroid's mean distance to its k nearest others; None for k or fewer.

        Exact: searched on the voxel lattice that voxelize left marked (and that this clears),
        within two rings; the few isolated centroids beyond are searched in larger buckets.
        """
        k = self.config.outlier_neighbours
        used, self._used = self._used, 0
        try:
            if len(centroids) <= k:
                return None
            mean_distance = lattice_mean_neighbour_distance(
                centroids, self._cells[:used], self._slots, self._dims, self._anchor,
                self.config.voxel_size, k, 2)
        finally:
            release(self._slots, self._cells, used)
        isolated = np.flatnonzero(np.isnan(mean_distance))
        if len(isolated):
            # Buckets of eight voxels, no ring limit: cheaper than building a k-d tree over an
            # HD720 frame's centroids for these few (docs/benchmark.md).
            mean_distance[isolated] = mean_neighbour_distance(
                centroids, isolated, k, 8 * self.config.voxel_size, -1)
        return mean_distance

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
        inliers = count_inliers(sample, normals, offsets, c.ground_threshold)
        best = int(np.argmax(inliers))
        plane = np.append(normals[best], offsets[best])
        members = candidates[np.abs(candidates @ plane[:3] + plane[3]) <= c.ground_threshold]
        if len(members) < c.ground_min_voxels:
            return mounting, 'mounting'
        centre = members.mean(axis=0)
        # Least-squares normal: the scatter matrix's eigenvector of the smallest eigenvalue (the
        # last right singular vector of members - centre; eigh of 3 x 3 is cheaper than an SVD).
        offsets = members - centre
        _, vectors = np.linalg.eigh(offsets.T @ offsets)
        normal = vectors[:, 0] * np.sign(vectors[2, 0])
        if normal[2] < math.cos(c.ground_max_tilt):
            return mounting, 'mounting'
        return np.append(normal, -normal @ centre), 'ransac'

    def project(self, centres: np.ndarray, plane: np.ndarray,
                counts: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Classify voxels by height above the plane and project them onto the grid.

        `counts` are the voxels' points: an obstacle cell needs obstacle_min_points of them.
        """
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
        points = np.bincount(rows[keep] * self.cells + cols[keep], weights=counts[keep],
                             minlength=self.cells ** 2)
        grid.reshape(-1)[points >= max(1, c.obstacle_min_points)] = OBSTACLE
        return grid, centres[obstacle]


def packed_view(points: np.ndarray) -> Optional[np.ndarray]:
    """Return a flat float32 view of x, y, z laid out as the ZED does (16-byte points), or None.

    Matches (rows, cols, 3) float32 views whose x, y, z are consecutive and whose points follow
    each other 16 bytes apart without row padding; the flat view then covers the fourth field of
    every point, which the cloud's buffer holds.
    """
    if points.dtype != np.float32 or points.ndim != 3 or points.size == 0:
        return None
    rows, cols, _ = points.shape
    if points.strides[1:] != (16, 4) or (rows > 1 and points.strides[0] != 16 * cols):
        return None
    return np.lib.stride_tricks.as_strided(points, shape=(rows * cols * 4,), strides=(4,),
                                           writeable=False)


@dataclass
class MountCheck:
    """How a fitted ground plane disagrees with the mounting, and the mounting it implies."""

    tilt: float
    'Angle between the fitted ground normal and base_link z (rad).'
    height: float
    'Height of the fitted ground under the base_link origin (m); 0 when the mounting is right.'
    estimate: CameraMount
    'The mounting under which the fitted ground would be the plane z = 0 (yaw kept).'


def check_mount(plane: np.ndarray, mount: CameraMount) -> MountCheck:
    """Compare a fitted ground plane in base_link (a, b, c, d; c > 0) with the mounting's z = 0.

    The ground cannot tell yaw, nor x and y: the estimate rotates the mounting by the smallest
    rotation that takes the fitted normal to z and shifts it up by the plane's offset, so a user
    can copy its camera_z, camera_pitch and camera_roll.
    """
    from scipy.spatial.transform import Rotation
    normal = np.asarray(plane[:3], dtype=float)
    scale = np.linalg.norm(normal)
    normal, offset = normal / scale, float(plane[3]) / scale
    tilt = math.acos(min(1.0, max(-1.0, normal[2])))
    # For one pair of vectors, align_vectors returns the smallest rotation between them.
    correction = Rotation.align_vectors([[0.0, 0.0, 1.0]], [normal])[0].as_matrix()
    estimate = CameraMount.from_pose(correction @ mount.rotation(),
                                     correction @ mount.translation() + [0.0, 0.0, offset])
    return MountCheck(tilt, float(-offset / normal[2]), estimate)
