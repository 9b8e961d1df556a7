# Generated from the parameter dataclasses (scripts/parameters.py): edit those.
/**/perception_node:
  ros__parameters:
    use_tf: true  # take the camera mounting from TF (base_frame <- the cloud frame, as the URDF publishes it); the camera_* parameters stay in force until TF knows it, and always with use_tf false
    camera_frame: zed_left_camera_frame  # the frame clouds must be in (the ZED wrapper's <camera_name>_left_camera_frame); a cloud in another frame is dropped with the reason
    mount_check_tilt: 0.087  # warn when the fitted ground tilts more than this from the mounting's (rad; the median over the last mount_check_frames fits)
    mount_check_height: 0.08  # warn when the fitted ground lies further than this from base_link z = 0 (m)
    mount_check_frames: 20  # clouds the mount check and the ground-fallback warning look back over
    activate_on_start: true  # configure and activate the lifecycle node at start (ros2 run); false: wait for a lifecycle manager (nav2's lifecycle_manager) to drive configure and activate
    cloud_topic: /zed/zed_node/point_cloud/cloud_registered  # PointCloud2 topic (the ZED ROS 2 wrapper default)
    grid_topic: perception/occupancy_grid  # OccupancyGrid output topic
    lawn_grid_topic: perception/lawn_grid  # OccupancyGrid of the ground by colour (0 lawn, 100 not lawn, -1 no ground seen), beside the obstacle grid; with classify_lawn and a cloud with rgb
    publish_class_clouds: false  # also publish the sampled points of each class (perception/class_points/lawn, /not_lawn and /obstacle, PointCloud2 in base_frame), as the source thesis has
    base_frame: base_link  # frame of the output grid (REP-105)
    publish_obstacle_points: false  # also publish the obstacle points as a PointCloud2
    camera_x: 0.25  # camera position in base_link, x forward (m)
    camera_y: 0.0  # camera position in base_link, y left (m)
    camera_z: 0.45  # camera height above the ground plane of base_link (m)
    camera_roll: 0.0  # camera roll in base_link (rad)
    camera_pitch: 0.35  # camera pitch in base_link, positive looks down (rad)
    camera_yaw: 0.0  # camera yaw in base_link (rad)
    min_range: 0.3  # Points nearer to the camera than this are dropped.
    max_range: 8.0  # Points farther from the camera than this are dropped.
    pixel_stride: 1  # Keep every n-th row and column of an organized cloud (1 keeps all).
    voxel_size: 0.05  # Edge of the voxel grid cells.
    outlier_neighbours: 8  # k of the statistical outlier removal (neighbours per point).
    outlier_std_ratio: 1.0  # A point is an outlier when its mean neighbour distance exceeds mean + ratio x std.
    outlier_keep_points: 4  # A voxel of at least this many points is never an outlier (0: the PCL rule alone).
    ground_threshold: 0.04  # RANSAC inlier distance to the ground plane.
    ground_max_tilt: 0.35  # Largest angle (rad) between the ground normal and base_link z.
    ground_search_height: 0.25  # Only points within this height of the mounting ground plane are ground candidates.
    ground_min_voxels: 150  # Fewer ground inliers than this: use the mounting ground plane (z = 0 in base_link).
    ransac_iterations: 64  # Plane hypotheses tried by RANSAC.
    ground_tolerance: 0.05  # Points within this height of the ground plane are ground.
    obstacle_min_height: 0.08  # Points higher than this above the ground (and not above max) are obstacles.
    obstacle_max_height: 0.6  # The robot height: points above it do not block the robot.
    obstacle_min_points: 3  # Points (before the voxel grid) an obstacle cell needs in its obstacle voxels.
    grid_resolution: 0.1  # Edge of an occupancy grid cell.
    grid_size: 8.0  # Side of the square grid, centred on base_link.
    seed: 0  # Seed of the RANSAC sampler (repeatable grids).
    classify_lawn: true  # class ground points as lawn or not from the cloud rgb, and publish the lawn grid
    lawn_index_min: 0.15  # lowest excess green 2g - r - b (chromatic coordinates) of a lawn point
    lawn_green_over_red: 1.1  # the green of a lawn point must be at least this times its red (yellow is not lawn)
    lawn_min_brightness: 60  # R + G + B below this (0-765): too dark to tell, not lawn
    lawn_min_fraction: 0.5  # share of the ground samples of a cell that must be lawn for a lawn cell
    lawn_samples: 30000  # pixels whose colour is read, about: every n-th row and column of an organized cloud, n = round(sqrt(pixels / lawn_samples))
