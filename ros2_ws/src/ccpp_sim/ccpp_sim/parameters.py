"""sim_node's parameters, documented once (config/sim_node.yaml is generated from them)."""

from dataclasses import dataclass

from ccpp_common.parameters import parameter


@dataclass
class SimParameters:
    """Parameters of sim_node: the world and camera are fixed at start-up, the noise is not."""

    world: str = parameter('garden:7:8', 'garden:SEED:SIZE or a world file (.yaml or .txt)',
                           read_only=True)
    cell_size: float = parameter(0.5, 'world cell edge (m)', 0.05, 5.0, read_only=True)
    start_x: float = parameter(0.25, 'start x in odom (m)', -1e6, 1e6, read_only=True)
    start_y: float = parameter(0.25, 'start y in odom (m)', -1e6, 1e6, read_only=True)
    start_yaw: float = parameter(0.0, 'start yaw (rad)', -3.1416, 3.1416, read_only=True)
    physics_rate: float = parameter(50.0, 'integration and odometry rate (Hz)', 1.0, 1000.0,
                                    read_only=True)
    cloud_rate: float = parameter(5.0, 'point cloud rate (Hz)', 0.1, 60.0, read_only=True)
    cloud_width: int = parameter(320, 'point cloud columns (HD720 is 1280)', 16, 2208,
                                 read_only=True)
    cloud_height: int = parameter(180, 'point cloud rows (HD720 is 720)', 9, 1242,
                                  read_only=True)
    horizontal_fov: float = parameter(1.5, 'horizontal field of view (rad)', 0.1, 3.0,
                                      read_only=True)
    max_range: float = parameter(10.0, 'farthest depth, NaN beyond (m)', 0.5, 40.0,
                                 read_only=True)
    depth_noise: float = parameter(0.005, 'relative depth noise at 1 m, grows with range',
                                   0.0, 0.1)
    outlier_fraction: float = parameter(0.001, 'fraction of pixels with a random depth',
                                        0.0, 0.5)
    nan_fraction: float = parameter(0.05, 'fraction of pixels without depth', 0.0, 0.9)
    odometry_noise: float = parameter(0.0, 'odometry noise per metre and radian', 0.0, 1.0)
    cmd_timeout: float = parameter(0.5, 'stop when no cmd_vel for this long (s)', 0.01, 10.0)
    camera_x: float = parameter(0.25, 'camera x in base_link (m)', -5.0, 5.0, read_only=True)
    camera_z: float = parameter(0.45, 'camera height (m)', 0.0, 5.0, read_only=True)
    camera_pitch: float = parameter(0.35, 'camera pitch, positive down (rad)', -1.5708, 1.5708,
                                    read_only=True)
    cloud_topic: str = parameter('/zed/zed_node/point_cloud/cloud_registered', 'cloud topic',
                                 read_only=True)
    camera_frame: str = parameter('zed_left_camera_frame', 'cloud frame', read_only=True)
    seed: int = parameter(0, 'seed of the noise', 0, 2 ** 31 - 1, read_only=True)
