"""sim_node: a kinematic stand-in for the robot and its ZED camera.

Integrates cmd_vel into nav_msgs/Odometry (odom -> base_link) on a differential drive, and
publishes a ray-cast ZED PointCloud2 in the wrapper's layout, topic and frame. The world is a
generated garden or a file (map_server YAML or a text grid); the DropObstacle service adds an
obstacle during a run.
"""

import math
from pathlib import Path
from typing import Set

from builtin_interfaces.msg import Time
from ccpp_msgs.srv import DropObstacle
from geometry_msgs.msg import TransformStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from tf2_msgs.msg import TFMessage

from ccpp_common.node_main import run_node
from ccpp_common.ros_parameters import apply_parameter_changes, declare_parameters
from ccpp_perception.messages import zed_cloud
from ccpp_perception.pipeline import CameraMount
from ccpp_perception.tools.synthetic import render_cloud, ZedCamera
from ccpp_sim.parameters import SimParameters
from ccpp_sim.world import RobotState, SimWorld, step_diff_drive


class SimNode(Node):
    """Differential drive + ZED camera in a box world."""

    def __init__(self, **kwargs) -> None:
        super().__init__('sim_node', **kwargs)
        p = self.params = declare_parameters(self, SimParameters)
        if p.world.startswith('garden:'):
            _, seed, size = p.world.split(':')
            self.world = SimWorld.garden(int(seed), int(size), p.cell_size)
        else:
            self.world = SimWorld.from_file(Path(p.world), p.cell_size)
        if self.world.is_blocked(p.start_x, p.start_y):
            raise ValueError(f'start ({p.start_x}, {p.start_y}) is inside an obstacle')
        self.state = RobotState(p.start_x, p.start_y, p.start_yaw)
        self.rng = np.random.default_rng(p.seed)
        fx = (p.cloud_width / 2) / math.tan(p.horizontal_fov / 2)
        self.camera = ZedCamera(p.cloud_width, p.cloud_height, fx, fx, p.max_range,
                                CameraMount(p.camera_x, 0.0, p.camera_z, 0.0, p.camera_pitch))
        self.boxes = self.world.boxes()  # rebuilt only when an obstacle is dropped
        self.paving = self.world.paving_patches()
        self.command = (0.0, 0.0)
        self.last_command = -1e9
        self.collisions = 0
        self.odom_publisher = self.create_publisher(Odometry, '/odom', 50)
        # TF as robot_state_publisher and a diff-drive controller publish it: odom -> base_link
        # on /tf with every odometry message, base_link -> the camera once on /tf_static.
        self.tf_publisher = self.create_publisher(TFMessage, '/tf', 100)
        static = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.tf_static_publisher = self.create_publisher(TFMessage, '/tf_static', static)
        self.tf_static_publisher.publish(TFMessage(transforms=[self.camera_transform()]))
        self.cloud_publisher = self.create_publisher(PointCloud2, p.cloud_topic,
                                                     qos_profile_sensor_data)
        # cmd_vel as Twist or TwistStamped, whichever its publishers send (see follow_cmd_vel).
        self.command_type = Twist
        self.command_subscription = self.create_subscription(Twist, 'cmd_vel', self.on_command,
                                                             10)
        self.create_timer(0.2, self.follow_cmd_vel)
        self.create_service(DropObstacle, 'sim/drop_obstacle', self.on_drop)
        apply_parameter_changes(self, SimParameters, lambda: self.params, self.apply)
        self.create_timer(1.0 / p.physics_rate, self.physics)
        self.create_timer(1.0 / p.cloud_rate, self.publish_cloud)

    def apply(self, params: SimParameters, changed: Set[str]) -> None:
        """Put changed noise and timeout parameters in force (the others are read-only)."""
        self.params = params
        self.get_logger().info(f'parameters changed: {", ".join(sorted(changed))}')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def follow_cmd_vel(self) -> None:
        """Subscribe to cmd_vel with the type its publishers use: Twist or TwistStamped."""
        name = self.resolve_topic_name('cmd_vel')
        types = {info.topic_type for info in self.get_publishers_info_by_topic(name)}
        wanted = (TwistStamped if types == {'geometry_msgs/msg/TwistStamped'} else
                  Twist if types == {'geometry_msgs/msg/Twist'} else self.command_type)
        if len(types) > 1:
            self.get_logger().warning(f'{name} has publishers of {sorted(types)}; following '
                                      f'{self.command_type.__name__}', throttle_duration_sec=5.0)
        if wanted is not self.command_type:
            self.destroy_subscription(self.command_subscription)
            self.command_type = wanted
            self.command_subscription = self.create_subscription(wanted, 'cmd_vel',
                                                                 self.on_command, 10)
            self.get_logger().info(f'cmd_vel: following {wanted.__name__}')

    def on_command(self, message) -> None:
        twist = message.twist if isinstance(message, TwistStamped) else message
        self.command = (twist.linear.x, twist.angular.z)
        self.last_command = self.now()

    def on_drop(self, request, response):
        cells = self.world.drop_obstacle(request.x, request.y, request.size, request.height)
        self.boxes = self.world.boxes()
        response.success = bool(cells)
        response.message = f'obstacle on cells {cells}' if cells else 'outside the world'
        return response

    def physics(self) -> None:
        linear, angular = self.command
        if self.now() - self.last_command > self.params.cmd_timeout:
            linear = angular = 0.0
        if not step_diff_drive(self.state, linear, angular, 1.0 / self.params.physics_rate,
                               self.world, self.rng, self.params.odometry_noise):
            self.collisions += 1
            self.get_logger().warning('the robot touched an obstacle: stopped',
                                      throttle_duration_sec=2.0)
        odometry = Odometry()
        odometry.header.stamp = self.get_clock().now().to_msg()
        odometry.header.frame_id, odometry.child_frame_id = 'odom', 'base_link'
        pose = odometry.pose.pose
        pose.position.x, pose.position.y = self.state.x, self.state.y
        pose.orientation.z = math.sin(self.state.yaw / 2)
        pose.orientation.w = math.cos(self.state.yaw / 2)
        odometry.twist.twist.linear.x = self.state.linear
        odometry.twist.twist.angular.z = self.state.angular
        self.odom_publisher.publish(odometry)
        moving = TransformStamped(header=odometry.header, child_frame_id='base_link')
        moving.transform.translation.x, moving.transform.translation.y = pose.position.x, \
            pose.position.y
        moving.transform.rotation = pose.orientation
        self.tf_publisher.publish(TFMessage(transforms=[moving]))

    def camera_transform(self) -> TransformStamped:
        """Return base_link -> the camera frame: the mounting the clouds are rendered with."""
        p = self.params
        mount = TransformStamped(child_frame_id=p.camera_frame)
        mount.header.stamp = self.get_clock().now().to_msg()
        mount.header.frame_id = 'base_link'
        mount.transform.translation.x, mount.transform.translation.z = p.camera_x, p.camera_z
        mount.transform.rotation.y = math.sin(p.camera_pitch / 2)  # pitch about y, down
        mount.transform.rotation.w = math.cos(p.camera_pitch / 2)
        return mount

    def publish_cloud(self) -> None:
        p = self.params
        stamp = self.get_clock().now().to_msg()
        points = render_cloud(self.camera, self.boxes, self.rng, p.nan_fraction,
                              p.outlier_fraction, p.depth_noise,
                              (self.state.x, self.state.y, self.state.yaw), self.paving)
        self.cloud_publisher.publish(zed_cloud(points, Time(sec=stamp.sec,
                                                            nanosec=stamp.nanosec),
                                               p.camera_frame))


def main(args=None) -> None:
    run_node(SimNode, 'sim_node', args)


if __name__ == '__main__':
    main()
