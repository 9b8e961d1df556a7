# Generated from the parameter dataclasses (scripts/parameters.py): edit those.
/**/sim_node:
  ros__parameters:
    world: 'garden:7:8'  # garden:SEED:SIZE or a world file (.yaml or .txt)
    cell_size: 0.5  # world cell edge (m)
    start_x: 0.25  # start x in odom (m)
    start_y: 0.25  # start y in odom (m)
    start_yaw: 0.0  # start yaw (rad)
    physics_rate: 50.0  # integration and odometry rate (Hz)
    cloud_rate: 5.0  # point cloud rate (Hz)
    cloud_width: 320  # point cloud columns (HD720 is 1280)
    cloud_height: 180  # point cloud rows (HD720 is 720)
    horizontal_fov: 1.5  # horizontal field of view (rad)
    max_range: 10.0  # farthest depth, NaN beyond (m)
    depth_noise: 0.005  # relative depth noise at 1 m, grows with range
    outlier_fraction: 0.001  # fraction of pixels with a random depth
    nan_fraction: 0.05  # fraction of pixels without depth
    odometry_noise: 0.0  # odometry noise per metre and radian
    cmd_timeout: 0.5  # stop when no cmd_vel for this long (s)
    camera_x: 0.25  # camera x in base_link (m)
    camera_z: 0.45  # camera height (m)
    camera_pitch: 0.35  # camera pitch, positive down (rad)
    cloud_topic: /zed/zed_node/point_cloud/cloud_registered  # cloud topic
    camera_frame: zed_left_camera_frame  # cloud frame
    seed: 0  # seed of the noise
