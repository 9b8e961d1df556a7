"""Publish a message repeatedly on a topic until a subscriber has matched, then a few more times.

Used by the cross-process tests:  python publish_until_heard.py {status|cloud} TOPIC SECONDS
"""

import sys
import time

import numpy as np
import rclpy
from rclpy.qos import qos_profile_sensor_data, QoSProfile


def coverage_status():
    from ccpp_msgs.msg import CoverageStatus
    status = CoverageStatus(state=CoverageStatus.STATE_COVERING, coverage_ratio=0.5,
                            covered_cells=42, known_free_cells=90, reachable_known_cells=84,
                            moves_made=57, revisits=3, budget_left=93)
    status.header.frame_id = 'odom'
    return status, QoSProfile(depth=10)


def hd720_cloud(width=1280, height=720):
    from sensor_msgs.msg import PointCloud2, PointField
    step = 16
    cloud = PointCloud2(height=height, width=width, point_step=step, row_step=step * width,
                        is_dense=False, is_bigendian=False)
    cloud.fields = [PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                    for i, name in enumerate(('x', 'y', 'z', 'rgb'))]
    points = np.random.default_rng(7).random((height * width, 4), dtype=np.float32)
    cloud.data = points.tobytes()
    cloud.header.frame_id = 'zed_left_camera_frame'
    return cloud, qos_profile_sensor_data


def main() -> None:
    kind, topic, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node('publish_until_heard')
    message, qos = {'status': coverage_status, 'cloud': hd720_cloud,
                    'hd2k': lambda: hd720_cloud(2208, 1242),
                    'hd2k-reliable': lambda: (hd720_cloud(2208, 1242)[0], QoSProfile(depth=5))
                    }[kind]()
    publisher = node.create_publisher(type(message), topic, qos)
    deadline = time.monotonic() + seconds
    extra = 0
    while time.monotonic() < deadline and extra < 20:
        if publisher.get_subscription_count() > 0:
            publisher.publish(message)
            extra += 1
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
