"""perception_node's parameters, documented once (config/perception_node.yaml is generated).

The node's own parameters are here; the pipeline's are the fields of
ccpp_perception.pipeline.PipelineConfig, declared beside them.
"""

from dataclasses import dataclass

from ccpp_common.parameters import parameter


@dataclass
class PerceptionParameters:
    """Topics, frames and the camera mounting of perception_node."""

    use_tf: bool = parameter(
        True, 'take the camera mounting from TF (base_frame <- the cloud frame, as the URDF '
        'publishes it); the camera_* parameters stay in force until TF knows it, and always '
        'with use_tf false', read_only=True)
    camera_frame: str = parameter(
        'zed_left_camera_frame', "the frame clouds must be in (the ZED wrapper's "
        '<camera_name>_left_camera_frame); a cloud in another frame is dropped with the reason',
        read_only=True)
    mount_check_tilt: float = parameter(
        0.087, "warn when the fitted ground tilts more than this from the mounting's (rad; "
        'the median over the last mount_check_frames fits)', 0.0, 1.5)
    mount_check_height: float = parameter(
        0.08, 'warn when the fitted ground lies further than this from base_link z = 0 (m)',
        0.0, 5.0)
    mount_check_frames: int = parameter(
        20, 'clouds the mount check and the ground-fallback warning look back over', 2, 10000,
        read_only=True)
    activate_on_start: bool = parameter(
        True, 'configure and activate the lifecycle node at start (ros2 run); false: wait for a '
        "lifecycle manager (nav2's lifecycle_manager) to drive configure and activate",
        read_only=True)

    cloud_topic: str = parameter('/zed/zed_node/point_cloud/cloud_registered',
                                 'PointCloud2 topic (the ZED ROS 2 wrapper default)',
                                 read_only=True)
    grid_topic: str = parameter('perception/occupancy_grid', 'OccupancyGrid output topic',
                                read_only=True)
    lawn_grid_topic: str = parameter(
        'perception/lawn_grid', 'OccupancyGrid of the ground by colour (0 lawn, 100 not lawn, '
        '-1 no ground seen), beside the obstacle grid; with classify_lawn and a cloud with rgb',
        read_only=True)
    publish_class_clouds: bool = parameter(
        False, 'also publish the sampled points of each class (perception/class_points/lawn, '
        '/not_lawn and /obstacle, PointCloud2 in base_frame), as the source thesis has',
        read_only=True)
    base_frame: str = parameter('base_link', 'frame of the output grid (REP-105)',
                                read_only=True)
    publish_obstacle_points: bool = parameter(
        False, 'also publish the obstacle points as a PointCloud2', read_only=True)
    camera_x: float = parameter(0.25, 'camera position in base_link, x forward (m)', -5.0, 5.0)
    camera_y: float = parameter(0.0, 'camera position in base_link, y left (m)', -5.0, 5.0)
    camera_z: float = parameter(0.45, 'camera height above the ground plane of base_link (m)',
                                0.0, 5.0)
    camera_roll: float = parameter(0.0, 'camera roll in base_link (rad)', -3.1416, 3.1416)
    camera_pitch: float = parameter(0.35, 'camera pitch in base_link, positive looks down (rad)',
                                    -1.5708, 1.5708)
    camera_yaw: float = parameter(0.0, 'camera yaw in base_link (rad)', -3.1416, 3.1416)
