"""The reference pipeline built from open3d calls, for the benchmark's speed and IoU comparison.

NaN drop -> crop -> voxel_down_sample -> remove_statistical_outlier -> segment_plane ->
projection, with the same parameters, crop box and classification as ObstacleGridPipeline.

The crop matters for the comparison: the outlier filter's threshold is a statistic over the whole
cloud, so voxels beyond the grid (up to max_range) would change which voxels inside it survive.
`crop=False` gives the uncropped variant, which the benchmark reports too.

The pipeline's two rules beyond PCL's are applied here as well, with numpy: a voxel of
outlier_keep_points points survives the outlier filter, and an obstacle cell needs
obstacle_min_points points (voxel_down_sample does not say how many points a voxel holds, so they
are counted from the points' voxel keys, on the lattice voxel_down_sample anchors).
"""

import numpy as np

from ccpp_perception.pipeline import crop_box, GROUND, OBSTACLE, PipelineConfig, UNSEEN


def reference_grid(points: np.ndarray, config: PipelineConfig, crop: bool = True,
                   counting: bool = True) -> np.ndarray:
    """Return the occupancy grid of the open3d reference pipeline for camera-frame points.

    counting=False leaves out the two point-count rules: open3d's calls alone, which the
    benchmark times.
    """
    import open3d as o3d
    c = config
    xyz = points.reshape(-1, 3).astype(np.float64)
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    distance = np.linalg.norm(xyz, axis=1)
    xyz = xyz[(distance >= c.min_range) & (distance <= c.max_range)]
    base = xyz @ c.mount.rotation().T + c.mount.translation()
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(base))
    if crop:
        cloud = cloud.crop(o3d.geometry.AxisAlignedBoundingBox(*crop_box(c)))
    raw = np.asarray(cloud.points)
    cloud = cloud.voxel_down_sample(c.voxel_size)
    if not counting:
        cloud, _ = cloud.remove_statistical_outlier(nb_neighbors=c.outlier_neighbours,
                                                    std_ratio=c.outlier_std_ratio)
        return project(np.asarray(cloud.points), np.ones(len(cloud.points)), cloud, c, 1)
    anchor = raw.min(axis=0) - 0.5 * c.voxel_size if len(raw) else np.zeros(3)
    centres = np.asarray(cloud.points)
    # The voxel keys of the points and of the centroids, numbered together: a centroid's number
    # is its voxel's, whose points bincount counts.
    keys = np.floor((np.concatenate([raw, centres]) - anchor) / c.voxel_size).astype(np.int64)
    _, number = np.unique(keys, axis=0, return_inverse=True)
    number = number.reshape(-1)
    counts = np.bincount(number[:len(raw)], minlength=len(keys))[number[len(raw):]]
    _, kept = cloud.remove_statistical_outlier(nb_neighbors=c.outlier_neighbours,
                                               std_ratio=c.outlier_std_ratio)
    survive = np.zeros(len(centres), dtype=bool)
    survive[np.asarray(kept, dtype=np.int64)] = True
    if c.outlier_keep_points > 0:
        survive |= counts >= c.outlier_keep_points
    cloud = cloud.select_by_index(np.flatnonzero(survive))
    return project(np.asarray(cloud.points), counts[survive], cloud, c, c.obstacle_min_points)


def project(pts: np.ndarray, counts: np.ndarray, cloud, c: PipelineConfig,
            min_points: int) -> np.ndarray:
    """Fit the ground with open3d's segment_plane and project the voxels onto the grid."""
    near_ground = np.abs(pts[:, 2]) <= c.ground_search_height
    plane = np.array([0.0, 0.0, 1.0, 0.0])
    if near_ground.sum() >= c.ground_min_voxels:
        candidates = cloud.select_by_index(np.flatnonzero(near_ground))
        model, inliers = candidates.segment_plane(c.ground_threshold, 3, 100)
        model = np.asarray(model) * np.sign(model[2])
        if len(inliers) >= c.ground_min_voxels and model[2] >= np.cos(c.ground_max_tilt):
            plane = model / np.linalg.norm(model[:3])
    height = pts @ plane[:3] + plane[3]
    cells = int(round(c.grid_size / c.grid_resolution))
    cols = np.floor((pts[:, 0] + c.grid_size / 2) / c.grid_resolution).astype(np.int64)
    rows = np.floor((pts[:, 1] + c.grid_size / 2) / c.grid_resolution).astype(np.int64)
    inside = (rows >= 0) & (rows < cells) & (cols >= 0) & (cols < cells)
    grid = np.full((cells, cells), UNSEEN, dtype=np.int8)
    ground = inside & (np.abs(height) <= c.ground_tolerance)
    grid[rows[ground], cols[ground]] = GROUND
    obstacle = inside & (height > c.obstacle_min_height) & (height <= c.obstacle_max_height)
    points = np.bincount(rows[obstacle] * cells + cols[obstacle], weights=counts[obstacle],
                         minlength=cells * cells)
    grid.reshape(-1)[points >= max(1, min_points)] = OBSTACLE
    return grid


def obstacle_iou(grid: np.ndarray, reference: np.ndarray) -> float:
    """Return the intersection over union of two grids' obstacle cells (1 when both are empty)."""
    ours, theirs = grid == OBSTACLE, reference == OBSTACLE
    union = (ours | theirs).sum()
    return float((ours & theirs).sum() / union) if union else 1.0
