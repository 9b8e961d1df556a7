#!/usr/bin/env bash
# Record bags/sim_run: 12 s of the closed loop on the small garden (sim_node at 160 x 90 px,
# perception_node, planner_node with the shipped model), topics: cloud, odometry, cmd_vel.
# Run from the repository root after `source scripts/env.sh`.
set -euo pipefail
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-71} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
world=$(pwd)/ros2_ws/src/ccpp_sim/worlds/small_garden.txt
out=bags/sim_run
rm -rf "$out"
sim_node --ros-args -p world:="$world" -p cloud_width:=160 -p cloud_height:=90 &
sim=$!
perception_node &
perception=$!
planner_node --ros-args -p map_rows:=8 -p map_cols:=8 -p map_origin_x:=0.0 -p map_origin_y:=0.0 \
    -p autostart:=true -p max_linear:=1.0 -p max_angular:=3.0 -p linear_gain:=4.0 \
    -p angular_gain:=5.0 &
planner=$!
sleep 4
python -m ccpp_sim.record /zed/zed_node/point_cloud/cloud_registered /odom /cmd_vel \
    --out "$out" --duration 12
kill -INT $planner; wait $planner || true
kill -INT $perception $sim; wait || true
du -sh "$out"
