"""ccpp-pcd-to-bag: turn an optical-frame PCD cloud into a ZED-layout cloud in an MCAP bag.

PCD clouds of stereo cameras are in the optical frame (z forward, x right, y down); the ZED ROS 2
wrapper publishes x forward, y left, z up. The cloud is rewritten as x, y, z, rgb float32 with
point_step 16, organized, NaN kept, and recorded as raw CDR into a rosbag2 MCAP bag.

    ccpp-pcd-to-bag table_scene_mug_stereo_textured.pcd bags/table_mug --frames 1
"""

import argparse
from pathlib import Path
import sys
from typing import Optional, Sequence

import numpy as np

from ccpp_perception.cloud_fields import pack_bgr

ZED_TOPIC = '/zed/zed_node/point_cloud/cloud_registered'
ZED_FRAME = 'zed_left_camera_frame'


def optical_to_rep103(optical: np.ndarray) -> np.ndarray:
    """Return points of an optical frame (z fwd, x right, y down) in REP-103 (x fwd, y left)."""
    return np.stack([optical[..., 2], -optical[..., 0], -optical[..., 1]], axis=-1)


def read_pcd_as_zed(path: Path) -> np.ndarray:
    """Read an organized PCD file; return (height, width, 4) float32 x, y, z, rgb in REP-103."""
    import open3d as o3d
    with open(path, 'rb') as handle:
        header = {}
        for _ in range(12):
            line = handle.readline().decode('ascii', 'replace').split()
            if line and line[0] in ('WIDTH', 'HEIGHT'):
                header[line[0]] = int(line[1])
    cloud = o3d.io.read_point_cloud(str(path), remove_nan_points=False,
                                    remove_infinite_points=False)
    points = np.asarray(cloud.points, dtype=np.float32)
    width, height = header.get('WIDTH', len(points)), header.get('HEIGHT', 1)
    if len(points) != width * height:
        raise ValueError(f'{path}: {len(points)} points, header says {width} x {height}')
    colours = np.asarray(cloud.colors) if cloud.has_colors() else np.zeros_like(points)
    zed = np.empty((height, width, 4), dtype=np.float32)
    zed[..., :3] = optical_to_rep103(points.reshape(height, width, 3))
    zed[..., 3] = pack_bgr(np.clip(colours[:, ::-1] * 255, 0, 255)).reshape(height, width)
    return zed


def write_cloud_bag(points: np.ndarray, bag: Path, frames: int = 1, period: float = 0.1,
                    start_ns: int = 1_700_000_000_000_000_000) -> None:
    """Record `frames` copies of a ZED cloud, `period` s apart, into an MCAP rosbag2 bag."""
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    from builtin_interfaces.msg import Time
    from ccpp_perception.messages import zed_cloud
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection(ZED_TOPIC, 'sensor_msgs/msg/PointCloud2',
                                           typestore=typestore)
        for frame in range(frames):
            stamp_ns = start_ns + int(frame * period * 1e9)
            stamp = Time(sec=stamp_ns // 10 ** 9, nanosec=stamp_ns % 10 ** 9)
            writer.write(connection, stamp_ns, serialize_message(zed_cloud(points, stamp,
                                                                           ZED_FRAME)))


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-pcd-to-bag', description=__doc__.split('\n')[0])
    parser.add_argument('pcd', type=Path)
    parser.add_argument('bag', type=Path, help='bag folder to create (must not exist)')
    parser.add_argument('--frames', type=int, default=1)
    args = parser.parse_args(argv)
    try:
        write_cloud_bag(read_pcd_as_zed(args.pcd), args.bag, args.frames)
    except (OSError, ValueError) as error:
        print(f'ccpp-pcd-to-bag: {error}', file=sys.stderr)
        return 1
    print(f'wrote {args.bag}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
