"""perception_node: ZED point cloud in, robot-centred occupancy grid (base_link) out.

Subscribes to the ZED wrapper's registered cloud with best-effort QoS (which matches best-effort
and reliable publishers), takes the raw CDR bytes and reads them in place with
ccpp_perception.cloud_cdr (rclpy's deserialisation of a 14.7 MB cloud is several times slower, and
rosbags' copies the points), runs ObstacleGridPipeline and publishes a
nav_msgs/OccupancyGrid stamped with the cloud's stamp. Clouds it cannot use are dropped with a
throttled warning that says why; the node keeps running.
"""

from dataclasses import dataclass, fields

from builtin_interfaces.msg import Time
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from ccpp_perception.cloud_cdr import read_point_cloud
from ccpp_perception.cloud_fields import CloudRejected, xyz_view
from ccpp_perception.messages import occupancy_grid, xyz_cloud
from ccpp_perception.pipeline import CameraMount, ObstacleGridPipeline, PipelineConfig

# name: (default, description, range); every PipelineConfig field and the camera mount.
PARAMETERS = {
    'cloud_topic': ('/zed/zed_node/point_cloud/cloud_registered',
                    'PointCloud2 topic (the ZED ROS 2 wrapper default)', None),
    'grid_topic': ('perception/occupancy_grid', 'OccupancyGrid output topic', None),
    'base_frame': ('base_link', 'frame of the output grid (REP-105)', None),
    'publish_obstacle_points': (False, 'also publish the obstacle points as a PointCloud2', None),
    'camera_x': (0.25, 'camera position in base_link, x forward (m)', (-5.0, 5.0)),
    'camera_y': (0.0, 'camera position in base_link, y left (m)', (-5.0, 5.0)),
    'camera_z': (0.45, 'camera height above the ground plane of base_link (m)', (0.0, 5.0)),
    'camera_roll': (0.0, 'camera roll in base_link (rad)', (-3.1416, 3.1416)),
    'camera_pitch': (0.35, 'camera pitch in base_link, positive looks down (rad)',
                     (-1.5708, 1.5708)),
    'camera_yaw': (0.0, 'camera yaw in base_link (rad)', (-3.1416, 3.1416)),
}
for _spec in fields(PipelineConfig):
    if _spec.name != 'mount':
        PARAMETERS[_spec.name] = (_spec.default, _spec.metadata['description'], None)


@dataclass
class PerceptionParameters:
    """Parameters in force; defaults in config/perception_node.yaml."""

    cloud_topic: str
    grid_topic: str
    base_frame: str
    publish_obstacle_points: bool
    pipeline: PipelineConfig


class PerceptionNode(Node):
    """Turns ZED clouds into occupancy grids."""

    def __init__(self, **kwargs) -> None:
        super().__init__('perception_node', **kwargs)
        values = {}
        for name, (default, description, limits) in PARAMETERS.items():
            descriptor = ParameterDescriptor(description=description)
            if limits and isinstance(default, float):
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=limits[0], to_value=limits[1])]
            elif limits and isinstance(default, int) and not isinstance(default, bool):
                descriptor.integer_range = [IntegerRange(from_value=int(limits[0]),
                                                         to_value=int(limits[1]), step=1)]
            self.declare_parameter(name, default, descriptor)
            values[name] = self.get_parameter(name).value
        mount = CameraMount(*(values[f'camera_{axis}'] for axis in
                              ('x', 'y', 'z', 'roll', 'pitch', 'yaw')))
        config = PipelineConfig(mount=mount, **{
            f.name: type(f.default)(values[f.name]) for f in fields(PipelineConfig)
            if f.name != 'mount'})
        self.params = PerceptionParameters(values['cloud_topic'], values['grid_topic'],
                                           values['base_frame'],
                                           values['publish_obstacle_points'], config)
        self.pipeline = ObstacleGridPipeline(config)
        self.pipeline.warm_up()
        self.clouds_received = 0
        self.clouds_rejected = 0
        grid_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
        self.grid_publisher = self.create_publisher(OccupancyGrid, self.params.grid_topic,
                                                    grid_qos)
        self.points_publisher = (self.create_publisher(
            PointCloud2, 'perception/obstacle_points', qos_profile_sensor_data)
            if self.params.publish_obstacle_points else None)
        self.create_subscription(PointCloud2, self.params.cloud_topic, self.on_cloud,
                                 qos_profile_sensor_data, raw=True)

    def on_cloud(self, raw: bytes) -> None:
        self.clouds_received += 1
        try:
            cloud = read_point_cloud(raw)
            points = xyz_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                              cloud.is_bigendian, cloud.data)
        except CloudRejected as reason:
            self.reject(str(reason))
            return
        except Exception as error:  # a CDR buffer that does not decode
            self.reject(f'undecodable PointCloud2 ({type(error).__name__}: {error})')
            return
        if points.shape[0] == 1 and cloud.height == 1:
            points = points[0]  # unorganized: (N, 3), no pixel stride
        result = self.pipeline.process(points)
        ros_stamp = Time(sec=cloud.stamp_sec, nanosec=cloud.stamp_nanosec)
        self.grid_publisher.publish(occupancy_grid(result.grid, self.params.pipeline, ros_stamp,
                                                   self.params.base_frame))
        if self.points_publisher is not None:
            self.points_publisher.publish(xyz_cloud(result.obstacle_points, ros_stamp,
                                                    self.params.base_frame))

    def reject(self, reason: str) -> None:
        self.clouds_rejected += 1
        self.last_rejection = reason
        self.get_logger().warning(f'dropped a cloud: {reason}', throttle_duration_sec=5.0)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = PerceptionNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT during start-up (numba may be compiling) shut rclpy down under the constructor:
        # its next rclpy call fails. That is a requested stop, not an error.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
