#!/usr/bin/env bash
# The demo: every classical planner on 200 thesis games and on the real basement map, with the
# table printed and a report (results.json, results.md, trajectories.png, coverage_vs_budget.png)
# written to out/demo/. Expects scripts/env.sh to be sourced (make demo does).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
planner_lib=$root/ros2_ws/install/ccpp_planner/lib/ccpp_planner
share=$root/ros2_ws/install/ccpp_planner/share/ccpp_planner
out=${CCPP_DEMO_OUT:-$root/out/demo}
echo '== 200 thesis games (10 x 10, 2-3 obstacles, budget 80-150) =='
"$planner_lib/ccpp-bench" --maps thesis:200:2026 --out "$out/thesis"
echo
echo '== the real basement SLAM map at 0.5 m cells =='
"$planner_lib/ccpp-bench" --scenarios "$share/scenarios/basement.yaml" --cell-size 0.5 \
    --curve-budgets '' --examples 2 --out "$out/basement"
echo
echo "report: $out (open thesis/trajectories.png and basement/trajectories.png)"
