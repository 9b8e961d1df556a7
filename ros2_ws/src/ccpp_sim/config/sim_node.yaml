sim_node:
  ros__parameters:
    world: garden:7:8          # garden:SEED:SIZE or a world file (.yaml map_server, .txt grid)
    cell_size: 0.5             # m
    start_x: 0.25              # m, odom
    start_y: 0.25              # m, odom
    start_yaw: 0.0             # rad
    physics_rate: 50.0         # Hz, integration and odometry
    cloud_rate: 5.0            # Hz
    cloud_width: 320           # px (HD720: 1280)
    cloud_height: 180          # px (HD720: 720)
    horizontal_fov: 1.5        # rad
    max_range: 10.0            # m
    depth_noise: 0.005         # relative at 1 m
    outlier_fraction: 0.001
    nan_fraction: 0.05
    odometry_noise: 0.0
    cmd_timeout: 0.5           # s
    camera_x: 0.25             # m
    camera_z: 0.45             # m
    camera_pitch: 0.35         # rad
    cloud_topic: /zed/zed_node/point_cloud/cloud_registered
    camera_frame: zed_left_camera_frame
    seed: 0
