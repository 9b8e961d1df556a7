"""ccpp-perception-scenes: obstacle recall and false cells on real scenes, against raw points.

Scenes (each a ZED-layout cloud: x, y, z, rgb float32 in the REP-103 camera frame):

* ``table + mug``: the real textured-light stereo cloud of ../shared/data (PCL, BSD-3);
* ``motorcycle, SGBM``: the Middlebury 2014 Motorcycle pair as scikit-image ships it (4 x
  down-sampled, with its calibration), matched here with OpenCV's StereoSGBM;
* ``motorcycle, ground truth``: the same scene from its structured-light ground-truth
  disparity (dense, the scene's true depth up to the benchmark's own error).

A scene's mounting is not known: the camera pose comes from its largest plane whose normal points
up in the camera (the floor, the table top), as a user would set camera_z and camera_pitch from
the node's mount estimate. The reference grid is built from the raw points, every one of them
(no voxel grid, no outlier filter): a cell is an obstacle when at least `--reference-points` raw
points lie in its obstacle band, seen when any raw point lies in it below the robot's height.

Per scene and pipeline variant: the recall of the reference's obstacle cells within one cell, and
the pipeline's obstacle cells farther than one cell from any reference one, as a share of the
seen cells. Prints a table and writes --out as JSON.
"""

import argparse
from dataclasses import dataclass, replace
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_common.report import print_table, write_json
from ccpp_perception.cloud_fields import pack_bgr
from ccpp_perception.pipeline import CameraMount, OBSTACLE, ObstacleGridPipeline, PipelineConfig
from ccpp_perception.tools.pcd_to_bag import optical_to_rep103, read_pcd_as_zed

SCENES_DIR = Path('ros2_ws/src/ccpp_perception/test/data/real_scenes')
TABLE_PCD = Path('../shared/data/pointclouds/table_scene_mug_stereo_textured.pcd')

# scikit-image's stereo_motorcycle docstring: the calibration of the 4 x down-sampled pair.
MOTORCYCLE = {'focal': 994.978, 'cx': 311.193, 'cy': 254.877, 'doffs': 31.086,
              'baseline': 0.193001}

# A table top is not a lawn: centimetre cells and voxels, obstacles from 3 cm up.
TABLE_SCALE = {'grid_resolution': 0.05, 'grid_size': 2.0, 'voxel_size': 0.01,
               'obstacle_min_height': 0.03, 'obstacle_max_height': 0.3,
               'ground_tolerance': 0.015, 'ground_threshold': 0.01, 'ground_search_height': 0.1,
               'max_range': 3.0}


@dataclass
class Scene:
    name: str
    cloud: np.ndarray
    '(H, W, 4) float32: x, y, z in the REP-103 camera frame, packed rgb.'
    scale: Dict
    'PipelineConfig fields of the scene (its size), beside the mounting.'
    source: str


def stereo_cloud(left_bgr: np.ndarray, disparity: np.ndarray, focal: float, cx: float,
                 cy: float, doffs: float, baseline: float) -> np.ndarray:
    """Return the ZED-layout cloud of a rectified pair's disparity (NaN where there is none)."""
    rows, cols = disparity.shape
    valid = np.isfinite(disparity) & (disparity > 0)
    depth = np.where(valid, baseline * focal / np.where(valid, disparity + doffs, 1.0), np.nan)
    u, v = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    optical = np.stack([(u - cx) * depth / focal, (v - cy) * depth / focal, depth], axis=-1)
    cloud = np.empty((rows, cols, 4), dtype=np.float32)
    cloud[..., :3] = optical_to_rep103(optical)
    cloud[..., 3] = pack_bgr(left_bgr)
    return cloud


def sgbm_disparity(left_bgr: np.ndarray, right_bgr: np.ndarray, max_disparity: int = 128,
                   block: int = 5) -> np.ndarray:
    """Return OpenCV StereoSGBM's disparity in pixels (NaN where it has none)."""
    import cv2
    left = cv2.cvtColor(left_bgr, cv2.COLOR_BGR2GRAY)
    right = cv2.cvtColor(right_bgr, cv2.COLOR_BGR2GRAY)
    matcher = cv2.StereoSGBM_create(
        minDisparity=0, numDisparities=max_disparity, blockSize=block, P1=8 * block * block,
        P2=32 * block * block, disp12MaxDiff=1, uniquenessRatio=10, speckleWindowSize=100,
        speckleRange=2, mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)
    disparity = matcher.compute(left, right).astype(np.float32) / 16.0
    disparity[disparity <= 0] = np.nan
    return disparity


def level_mount(cloud: np.ndarray, max_range: float = 8.0, seed: int = 0) -> CameraMount:
    """Return the mounting that puts the scene's largest upward plane at base_link z = 0.

    Planes from open3d's RANSAC, largest first; the first whose normal lies within 45 degrees of
    the camera's up wins. base_link x is the camera's forward direction laid onto that plane.
    """
    import open3d as o3d
    xyz = cloud[..., :3].reshape(-1, 3).astype(np.float64)
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    xyz = xyz[np.linalg.norm(xyz, axis=1) <= max_range]
    o3d.utility.random.seed(seed)
    points = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    for _ in range(4):
        model, inliers = points.segment_plane(0.01, 3, 500)
        normal, offset = np.asarray(model[:3]), float(model[3])
        normal, offset = normal / np.linalg.norm(normal), offset / np.linalg.norm(normal)
        if offset < 0:  # the camera (the origin) on the plane's positive side
            normal, offset = -normal, -offset
        if normal[2] >= np.cos(np.radians(45)):
            forward = np.array([1.0, 0.0, 0.0]) - normal[0] * normal
            forward /= np.linalg.norm(forward)
            rotation = np.stack([forward, np.cross(normal, forward), normal])
            return CameraMount.from_pose(rotation, np.array([0.0, 0.0, offset]))
        points = points.select_by_index(inliers, invert=True)
    raise ValueError('no upward plane in the scene')


def load_scenes(scenes_dir: Path = SCENES_DIR, table_pcd: Path = TABLE_PCD) -> List[Scene]:
    """Return the real scenes whose files exist."""
    import cv2
    scenes = []
    if table_pcd.is_file():
        scenes.append(Scene('table + mug (stereo PCD)', read_pcd_as_zed(table_pcd), TABLE_SCALE,
                            'PCL test data, BSD-3'))
    left, right = scenes_dir / 'motorcycle_left.png', scenes_dir / 'motorcycle_right.png'
    if left.is_file() and right.is_file():
        left_bgr, right_bgr = cv2.imread(str(left)), cv2.imread(str(right))
        scenes.append(Scene('motorcycle (Middlebury, SGBM)',
                            stereo_cloud(left_bgr, sgbm_disparity(left_bgr, right_bgr),
                                         **MOTORCYCLE), {},
                            'Middlebury 2014 via scikit-image, BSD-3'))
        truth = np.load(scenes_dir / 'motorcycle_disp.npz')['arr_0']
        scenes.append(Scene('motorcycle (Middlebury, ground-truth disparity)',
                            stereo_cloud(left_bgr, truth, **MOTORCYCLE), {},
                            'Middlebury 2014 via scikit-image, BSD-3'))
    return scenes


def base_points(cloud: np.ndarray, config: PipelineConfig) -> np.ndarray:
    """Return the cloud's finite points within range, in base_link (N, 3)."""
    xyz = cloud[..., :3].reshape(-1, 3).astype(np.float64)
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    distance = np.linalg.norm(xyz, axis=1)
    xyz = xyz[(distance >= config.min_range) & (distance <= config.max_range)]
    return xyz @ config.mount.rotation().T + config.mount.translation()


def reference_cells(cloud: np.ndarray, config: PipelineConfig, min_points: int):
    """Return (obstacle, seen) boolean grids from every raw point, on the mounting's ground."""
    points = base_points(cloud, config)
    cells = int(round(config.grid_size / config.grid_resolution))
    cols = np.floor((points[:, 0] + config.grid_size / 2) / config.grid_resolution).astype(int)
    rows = np.floor((points[:, 1] + config.grid_size / 2) / config.grid_resolution).astype(int)
    height = points[:, 2]
    inside = (rows >= 0) & (rows < cells) & (cols >= 0) & (cols < cells)
    band = inside & (height > config.obstacle_min_height) & (height <= config.obstacle_max_height)
    counts = np.bincount(rows[band] * cells + cols[band], minlength=cells * cells)
    seen_points = inside & (height >= -config.ground_tolerance) & (
        height <= config.obstacle_max_height)
    seen = np.bincount(rows[seen_points] * cells + cols[seen_points], minlength=cells * cells)
    return ((counts >= min_points).reshape(cells, cells), (seen > 0).reshape(cells, cells))


def score(grid: np.ndarray, obstacle: np.ndarray, seen: np.ndarray) -> Dict:
    """Return recall within one cell, and far false cells as a share of seen cells."""
    from scipy import ndimage
    ours = grid == OBSTACLE
    near_ours = ndimage.binary_dilation(ours, np.ones((3, 3), bool))
    near_reference = ndimage.binary_dilation(obstacle, np.ones((3, 3), bool))
    false = ours & ~near_reference
    return {'reference_cells': int(obstacle.sum()), 'obstacle_cells': int(ours.sum()),
            'seen_cells': int(seen.sum()),
            'recall': float((obstacle & near_ours).sum() / max(obstacle.sum(), 1)),
            'missed_cells': int((obstacle & ~near_ours).sum()),
            'false_cells': int(false.sum()),
            'false_share': float(false.sum() / max(seen.sum(), 1))}


VARIANTS = {
    'defaults': {},
    'PCL outlier rule, no point minimum': {'outlier_keep_points': 0, 'obstacle_min_points': 1},
}


def evaluate(scenes: Sequence[Scene], reference_points: int,
             variants: Dict[str, Dict] = VARIANTS) -> List[Dict]:
    """Return one row per scene and variant."""
    rows = []
    for scene in scenes:
        base = PipelineConfig(**scene.scale)
        config = replace(base, mount=level_mount(scene.cloud, base.max_range))
        obstacle, seen = reference_cells(scene.cloud, config, reference_points)
        for name, changes in variants.items():
            usable = {k: v for k, v in changes.items() if hasattr(config, k)}
            pipeline = ObstacleGridPipeline(replace(config, **usable))
            result = pipeline.process(np.ascontiguousarray(scene.cloud)[..., :3])
            rows.append({'scene': scene.name, 'variant': name, 'source': scene.source,
                         'mount': vars(config.mount), 'ground': result.ground_source,
                         **score(result.grid, obstacle, seen)})
    return rows


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-perception-scenes',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--scenes', type=Path, default=SCENES_DIR)
    parser.add_argument('--table-pcd', type=Path, default=TABLE_PCD)
    parser.add_argument('--reference-points', type=int, default=5,
                        help='raw points in its obstacle band that make a reference cell')
    parser.add_argument('--out', type=Path, help='JSON file to write')
    args = parser.parse_args(argv)
    scenes = load_scenes(args.scenes, args.table_pcd)
    if not scenes:
        print(f'no scenes under {args.scenes} nor at {args.table_pcd}', file=sys.stderr)
        return 2
    rows = evaluate(scenes, args.reference_points)
    print_table(('scene', 'pipeline', 'reference obstacle cells', 'recall within one cell',
                 'missed', 'false cells', 'false / seen cells'),
                [(r['scene'], r['variant'], r['reference_cells'], f'{r["recall"]:.3f}',
                  r['missed_cells'], r['false_cells'], f'{100 * r["false_share"]:.2f} %')
                 for r in rows])
    write_json(args.out, rows)
    return 0


if __name__ == '__main__':
    sys.exit(main())
