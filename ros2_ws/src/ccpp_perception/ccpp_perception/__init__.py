"""ccpp_perception: ZED point cloud to a robot-centred occupancy grid."""
