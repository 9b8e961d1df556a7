"""perception_node: ZED point cloud in, robot-centred occupancy grid out.

This first version subscribes to the ZED cloud and reports what it receives; the filtering,
ground estimation and projection pipeline arrives with the perception issue.
"""

from dataclasses import dataclass, field, fields

from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2


@dataclass
class PerceptionParameters:
    """Parameters of perception_node; defaults in config/perception_node.yaml."""

    cloud_topic: str = field(
        default='/zed/zed_node/point_cloud/cloud_registered',
        metadata={'description': 'PointCloud2 topic of the ZED ROS 2 wrapper'})


class PerceptionNode(Node):
    """Turns ZED clouds into occupancy grids."""

    def __init__(self, **kwargs) -> None:
        super().__init__('perception_node', **kwargs)
        values = {}
        for spec in fields(PerceptionParameters):
            self.declare_parameter(spec.name, spec.default,
                                   ParameterDescriptor(description=spec.metadata['description']))
            values[spec.name] = self.get_parameter(spec.name).value
        self.params = PerceptionParameters(**values)
        self.clouds_received = 0
        # Best-effort subscriptions match both best-effort and reliable publishers.
        self.create_subscription(PointCloud2, self.params.cloud_topic, self.on_cloud,
                                 qos_profile_sensor_data)

    def on_cloud(self, cloud: PointCloud2) -> None:
        self.clouds_received += 1
        self.get_logger().info(
            f'cloud {cloud.width}x{cloud.height} in {cloud.header.frame_id}',
            throttle_duration_sec=5.0)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = PerceptionNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
