"""TF with the simulator: sim_node publishes its TF tree, and perception follows it.

sim_node publishes odom -> base_link on /tf and base_link -> the camera on /tf_static;
perception takes the camera mounting from TF instead of its parameters.
"""

from pathlib import Path

from builtin_interfaces.msg import Time
from nav_msgs.msg import OccupancyGrid
import numpy as np
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from tf2_msgs.msg import TFMessage

from ccpp_perception.messages import zed_cloud
from ccpp_perception.perception_node import PerceptionNode
from ccpp_sim.sim_node import SimNode

WORLD = Path(__file__).resolve().parents[1] / 'worlds' / 'small_garden.txt'
SIM = {'world': str(WORLD), 'cloud_width': 160, 'cloud_height': 90, 'cloud_rate': 10.0,
       'camera_z': 0.6, 'camera_pitch': 0.5, 'start_x': 0.25, 'start_y': 0.25}


def overrides(values):
    return [Parameter(k, value=v) for k, v in values.items()]


def test_the_sim_publishes_its_tf_tree_and_perception_takes_the_camera_mounting_from_it(ros):
    sim = ros.add(SimNode(context=ros.context, parameter_overrides=overrides(SIM)))
    listener = ros.node('tf_listener')
    moving, static = [], []
    listener.create_subscription(TFMessage, '/tf', moving.append, 100)
    listener.create_subscription(TFMessage, '/tf_static', static.append, QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    # Perception starts after the sim, with the default mounting (z 0.45, pitch 0.35): a late
    # listener still gets the latched /tf_static.
    perception = ros.add(PerceptionNode(context=ros.context))
    assert perception.params.camera_z == 0.45
    assert ros.spin_until(lambda: moving and static and perception.mount_source == 'tf', 10.0)
    [camera] = static[-1].transforms
    assert (camera.header.frame_id, camera.child_frame_id) == ('base_link',
                                                               'zed_left_camera_frame')
    odom = moving[-1].transforms[0]
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_link')
    assert abs(odom.transform.translation.x - 0.25) < 0.05
    mount = perception.pipeline.config.mount
    assert abs(mount.z - 0.6) < 1e-6 and abs(mount.pitch - 0.5) < 1e-6
    assert abs(mount.x - 0.25) < 1e-6 and abs(mount.roll) < 1e-6 and abs(mount.yaw) < 1e-6
    # With the mounting TF gives, the ground the sim renders agrees with it.
    assert ros.spin_until(lambda: perception.mount_check is not None, 10.0)
    assert perception.mount_check.tilt < 0.02 and abs(perception.mount_check.height) < 0.03
    assert not perception.mount_warnings
    assert sim.collisions == 0


def test_a_cloud_in_another_frame_is_dropped_with_the_reason(ros):
    perception = ros.add(PerceptionNode(context=ros.context))
    publisher = ros.node('cloud_source').create_publisher(
        PointCloud2, perception.params.cloud_topic, qos_profile_sensor_data)
    points = np.zeros((20, 20, 4), dtype=np.float32)
    points[..., 0] = 2.0
    cloud = zed_cloud(points, Time(sec=1), 'zed_right_camera_frame')
    assert ros.spin_until(lambda: publisher.publish(cloud) or perception.clouds_rejected > 0,
                          10.0)
    assert perception.rejections == {'wrong frame': perception.clouds_rejected}
    assert "expected 'zed_left_camera_frame'" in perception.last_rejection


def test_without_use_tf_the_parameters_stay_the_mounting(ros):
    ros.add(SimNode(context=ros.context, parameter_overrides=overrides(SIM)))
    perception = ros.add(PerceptionNode(context=ros.context, parameter_overrides=overrides(
        {'use_tf': False})))
    grids = []
    ros.node('grid_listener').create_subscription(OccupancyGrid, 'perception/occupancy_grid',
                                                  grids.append, 10)
    assert ros.spin_until(lambda: len(grids) >= 3, 10.0)
    assert perception.mount_source == 'parameters' and perception.tf is None
    assert abs(perception.pipeline.config.mount.z - 0.45) < 1e-9
