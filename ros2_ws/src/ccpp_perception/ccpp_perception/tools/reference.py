"""The reference pipeline built from open3d calls, for the benchmark's speed and IoU comparison.

NaN drop -> crop -> voxel_down_sample -> remove_statistical_outlier -> segment_plane ->
projection, with the same parameters, crop box and classification as ObstacleGridPipeline.

The crop matters for the comparison: the outlier filter's threshold is a statistic over the whole
cloud, so voxels beyond the grid (up to max_range) would change which voxels inside it survive.
`crop=False` gives the uncropped variant, which the benchmark reports too.
"""

import numpy as np

from ccpp_perception.pipeline import crop_box, GROUND, OBSTACLE, PipelineConfig, UNSEEN


def reference_grid(points: np.ndarray, config: PipelineConfig, crop: bool = True) -> np.ndarray:
    """Return the occupancy grid of the open3d reference pipeline for camera-frame points."""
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
    cloud = cloud.voxel_down_sample(c.voxel_size)
    cloud, _ = cloud.remove_statistical_outlier(nb_neighbors=c.outlier_neighbours,
                                                std_ratio=c.outlier_std_ratio)
    pts = np.asarray(cloud.points)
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
    grid[rows[obstacle], cols[obstacle]] = OBSTACLE
    return grid


def obstacle_iou(grid: np.ndarray, reference: np.ndarray) -> float:
    """Return the intersection over union of two grids' obstacle cells (1 when both are empty)."""
    ours, theirs = grid == OBSTACLE, reference == OBSTACLE
    union = (ours | theirs).sum()
    return float((ours & theirs).sum() / union) if union else 1.0
