#!/usr/bin/env bash
# The demo: sim_node + perception_node + planner_node (shipped DQN) cover the bundled garden in a
# closed loop, recorded to an MCAP bag; the report (map_and_path.png, coverage_over_time.png,
# summary.json) goes to out/demo/. Expects scripts/env.sh to be sourced (make demo does).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${CCPP_DEMO_OUT:-$root/out/demo}
exec "$root/ros2_ws/install/ccpp_sim/lib/ccpp_sim/ccpp-demo" --out "$out" \
    --domain "${ROS_DOMAIN_ID:-42}" --timeout "${CCPP_DEMO_TIMEOUT:-300}"
