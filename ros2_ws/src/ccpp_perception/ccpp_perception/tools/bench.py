"""ccpp-perception-bench: time CDR bytes in -> OccupancyGrid out, per stage, against open3d.

Runs on (a) synthetic HD720 ZED clouds (ground, box obstacles, depth noise, outliers, NaN) and
(b) the real stereo cloud (table + mug) converted to the ZED layout, pinned to one CPU core.
Prints median and p95 per stage (the lawn classification and both grid messages included), the
open3d reference pipeline's time on the same frames, the speed-up and the obstacle IoU between
the two grids; writes everything to --out as JSON.
"""

import argparse
import json
import os
from pathlib import Path
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_perception.cloud_cdr import read_point_cloud
from ccpp_perception.cloud_fields import rgb_view, xyz_view
from ccpp_perception.lawn import classify_lawn, LawnConfig
from ccpp_perception.pipeline import CameraMount, OBSTACLE, ObstacleGridPipeline, PipelineConfig
from ccpp_perception.tools.reference import obstacle_iou, reference_grid
from ccpp_perception.tools.synthetic import garden_boxes, render_cloud, ZedCamera

# The real cloud's camera looks down at a table top 0.53 m below it, pitched 0.58 rad.
TABLE_CONFIG = {
    'mount': CameraMount(0.0, 0.0, 0.529, -0.019, 0.577, 0.0), 'grid_resolution': 0.05,
    'grid_size': 2.0, 'voxel_size': 0.01, 'obstacle_min_height': 0.03,
    'obstacle_max_height': 0.3, 'ground_tolerance': 0.015, 'ground_threshold': 0.01,
    'ground_search_height': 0.1, 'max_range': 3.0, 'pixel_stride': 1}


def synthetic_frames(count: int) -> List[np.ndarray]:
    """Return HD720 clouds of the garden scene with obstacles shifted per frame."""
    frames = []
    rng = np.random.default_rng(42)
    for index in range(count):
        shift = rng.uniform(-0.5, 0.5, size=2)
        boxes = [(x0 + shift[0], x1 + shift[0], y0 + shift[1], y1 + shift[1], h)
                 for x0, x1, y0, y1, h in garden_boxes()]
        frames.append(render_cloud(ZedCamera(), boxes, rng=np.random.default_rng(index)))
    return frames


def time_frames(name: str, frames: Sequence[np.ndarray], config: PipelineConfig,
                repeats: int) -> Dict:
    """Time the whole path and each stage on `frames`; compare with the open3d reference."""
    from builtin_interfaces.msg import Time
    from rclpy.serialization import serialize_message
    from ccpp_perception.messages import occupancy_grid, zed_cloud
    pipeline = ObstacleGridPipeline(config)
    pipeline.process(frames[0][..., :3])  # compile (or load) the numba loops before timing
    stages: Dict[str, List[float]] = {}
    totals, reference_times, ious, uncropped_ious = [], [], [], []
    for frame in frames:
        raw = serialize_message(zed_cloud(frame, Time(sec=1)))
        for _ in range(repeats):
            began = time.perf_counter()
            cloud = read_point_cloud(raw)
            points = xyz_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                              cloud.is_bigendian, cloud.data, cloud.row_step)
            decoded = time.perf_counter()
            result = pipeline.process(points)
            produced = time.perf_counter()
            colours = rgb_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                               cloud.data, cloud.row_step)
            lawn = classify_lawn(points, colours, result.ground_plane, pipeline, LawnConfig())
            classed = time.perf_counter()
            occupancy_grid(result.grid, config, Time(sec=cloud.stamp_sec))
            occupancy_grid(lawn.grid, config, Time(sec=cloud.stamp_sec))
            done = time.perf_counter()
            stages.setdefault('cdr_decode', []).append(decoded - began)
            for stage, seconds in result.stage_seconds.items():
                stages.setdefault(stage, []).append(seconds)
            stages.setdefault('lawn', []).append(classed - produced)
            stages.setdefault('grid_messages', []).append(done - classed)
            totals.append(done - began)
        began = time.perf_counter()
        reference_grid(frame[..., :3], config, counting=False)  # open3d's calls alone
        reference_times.append(time.perf_counter() - began)
        reference = reference_grid(frame[..., :3], config)
        ious.append(obstacle_iou(result.grid, reference))
        uncropped_ious.append(obstacle_iou(result.grid, reference_grid(frame[..., :3], config,
                                                                       crop=False)))
    summary = {stage: {'median_ms': 1e3 * float(np.median(v)),
                       'p95_ms': 1e3 * float(np.percentile(v, 95))} for stage, v in stages.items()}
    total = {'median_ms': 1e3 * float(np.median(totals)),
             'p95_ms': 1e3 * float(np.percentile(totals, 95))}
    reference_ms = 1e3 * float(np.median(reference_times))
    return {'name': name, 'frames': len(frames), 'repeats': repeats,
            'points_per_frame': int(frames[0].shape[0] * frames[0].shape[1]),
            'stages': summary, 'total': total, 'reference_median_ms': reference_ms,
            'speedup': reference_ms / total['median_ms'],
            'obstacle_iou_mean': float(np.mean(ious)), 'obstacle_iou_min': float(np.min(ious)),
            'obstacle_iou_uncropped_reference_mean': float(np.mean(uncropped_ious))}


def truth_comparison(count: int) -> Dict:
    """Compare grids of noisy HD720 frames with the grid of the same scene rendered noise-free.

    Per pipeline: recall of the true obstacle cells, and false obstacle cells more than one cell
    away from any true one, averaged over `count` frames.
    """
    from scipy import ndimage
    variants = {'ours': PipelineConfig(), 'ours, pixel_stride 2': PipelineConfig(pixel_stride=2)}
    sums: Dict[str, List[float]] = {}
    for index in range(count):
        rng = np.random.default_rng(100 + index)
        shift = rng.uniform(-0.5, 0.5, size=2)
        boxes = [(x0 + shift[0], x1 + shift[0], y0 + shift[1], y1 + shift[1], h)
                 for x0, x1, y0, y1, h in garden_boxes()]
        noisy = render_cloud(ZedCamera(), boxes, rng=np.random.default_rng(index))[..., :3]
        clean = render_cloud(ZedCamera(), boxes, rng=np.random.default_rng(index),
                             nan_fraction=0.0, outlier_fraction=0.0, depth_noise=0.0)[..., :3]
        truth = ObstacleGridPipeline().process(clean).grid == OBSTACLE
        near = ndimage.binary_dilation(truth)
        grids = {name: ObstacleGridPipeline(config).process(noisy).grid
                 for name, config in variants.items()}
        grids['open3d reference'] = reference_grid(noisy, PipelineConfig())
        grids['open3d reference, no crop'] = reference_grid(noisy, PipelineConfig(), crop=False)
        for name, grid in grids.items():
            seen = grid == OBSTACLE
            sums.setdefault(name, []).append(((seen & truth).sum() / max(truth.sum(), 1),
                                              (seen & ~near).sum()))
    return {name: {'recall': float(np.mean([v[0] for v in values])),
                   'far_false_cells': float(np.mean([v[1] for v in values]))}
            for name, values in sums.items()}


def print_report(report: Dict) -> None:
    print(f'\n## {report["name"]} ({report["frames"]} frames x {report["repeats"]}, '
          f'{report["points_per_frame"]:,} points each)\n')
    print('| stage | median ms | p95 ms |')
    print('|---|---|---|')
    for stage, times in report['stages'].items():
        print(f'| {stage} | {times["median_ms"]:.2f} | {times["p95_ms"]:.2f} |')
    total = report['total']
    print(f'| **CDR in -> OccupancyGrid out** | **{total["median_ms"]:.2f}** | '
          f'**{total["p95_ms"]:.2f}** |')
    print(f'\nopen3d reference: {report["reference_median_ms"]:.1f} ms median; speed-up '
          f'{report["speedup"]:.1f}x; obstacle IoU with the reference: mean '
          f'{report["obstacle_iou_mean"]:.3f}, min {report["obstacle_iou_min"]:.3f} (reference '
          f'without the crop: {report["obstacle_iou_uncropped_reference_mean"]:.3f})')


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-perception-bench',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--frames', type=int, default=10, help='synthetic HD720 frames')
    parser.add_argument('--repeats', type=int, default=5, help='timed runs per frame')
    parser.add_argument('--real-pcd', type=Path,
                        default=Path('../shared/data/pointclouds/'
                                     'table_scene_mug_stereo_textured.pcd'))
    parser.add_argument('--truth-frames', type=int, default=0,
                        help='also compare with noise-free renderings of this many frames')
    parser.add_argument('--out', type=Path, help='JSON file to write')
    args = parser.parse_args(argv)
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    reports = [time_frames('synthetic HD720 ZED clouds', synthetic_frames(args.frames),
                           PipelineConfig(), args.repeats)]
    if args.real_pcd.is_file():
        from ccpp_perception.tools.pcd_to_bag import read_pcd_as_zed
        reports.append(time_frames('real stereo cloud (table + mug, 640 x 480)',
                                   [read_pcd_as_zed(args.real_pcd)],
                                   PipelineConfig(**TABLE_CONFIG), args.repeats * 4))
    for report in reports:
        print_report(report)
    if args.truth_frames:
        truth = truth_comparison(args.truth_frames)
        reports.append({'name': 'noise-free truth', 'frames': args.truth_frames, **truth})
        print(f'\n## against noise-free renderings ({args.truth_frames} HD720 frames)\n')
        print('| grid | recall of true obstacle cells | false cells > 1 cell from any |')
        print('|---|---|---|')
        for name, figures in truth.items():
            print(f'| {name} | {figures["recall"]:.3f} | {figures["far_false_cells"]:.1f} |')
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(reports, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
