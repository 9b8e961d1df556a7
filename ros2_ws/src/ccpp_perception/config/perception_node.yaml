perception_node:
  ros__parameters:
    cloud_topic: /zed/zed_node/point_cloud/cloud_registered
