"""Conversions between the pipeline's numpy arrays and ROS messages (no rclpy node code)."""

import array

from builtin_interfaces.msg import Time
from nav_msgs.msg import OccupancyGrid
import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from ccpp_perception.pipeline import PipelineConfig


def occupancy_grid(grid: np.ndarray, config: PipelineConfig, stamp: Time,
                   frame_id: str = 'base_link') -> OccupancyGrid:
    """Return the robot-centred OccupancyGrid of a pipeline grid (row = y, col = x)."""
    message = OccupancyGrid()
    message.header.stamp = stamp
    message.header.frame_id = frame_id
    info = message.info
    info.map_load_time = stamp
    info.resolution = float(config.grid_resolution)
    info.height, info.width = grid.shape
    info.origin.position.x = -config.grid_size / 2.0
    info.origin.position.y = -config.grid_size / 2.0
    info.origin.orientation.w = 1.0
    message.data = array.array('b', grid.astype(np.int8).tobytes())
    return message


def grid_array(message: OccupancyGrid) -> np.ndarray:
    """Return the (height, width) int8 array of an OccupancyGrid."""
    return np.asarray(message.data, dtype=np.int8).reshape(message.info.height, message.info.width)


def xyz_cloud(points: np.ndarray, stamp: Time, frame_id: str) -> PointCloud2:
    """Return an unorganized float32 x, y, z PointCloud2 of (N, 3) points (for RViz)."""
    points = np.ascontiguousarray(points, dtype=np.float32)
    cloud = PointCloud2(height=1, width=len(points), point_step=12, row_step=12 * len(points),
                        is_dense=True, is_bigendian=False)
    cloud.header.stamp = stamp
    cloud.header.frame_id = frame_id
    cloud.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                    for i, n in enumerate('xyz')]
    cloud.data = points.tobytes()
    return cloud


def zed_cloud(points: np.ndarray, stamp: Time,
              frame_id: str = 'zed_left_camera_frame') -> PointCloud2:
    """Return an organized ZED-layout PointCloud2 (x, y, z, rgb float32, point_step 16)."""
    height, width, _ = points.shape
    cloud = PointCloud2(height=height, width=width, point_step=16, row_step=16 * width,
                        is_dense=False, is_bigendian=False)
    cloud.header.stamp = stamp
    cloud.header.frame_id = frame_id
    cloud.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                    for i, n in enumerate(('x', 'y', 'z', 'rgb'))]
    cloud.data = np.ascontiguousarray(points, dtype=np.float32).tobytes()
    return cloud
