#!/usr/bin/env bash
# The coverage benchmark: every classical planner and the DQN policies on 1000 held-out thesis
# maps, plus the real basement map; results in out/bench-*/. Expects scripts/env.sh sourced.
# Games are split over JOBS processes (default: every core); the two rollout planners take most
# of the time (dqn-rollout about 2 s a game on one core).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
lib=$root/ros2_ws/install/ccpp_learning/lib/ccpp_learning
share=$root/ros2_ws/install/ccpp_planner/share/ccpp_planner
jobs=${JOBS:-$(nproc)}
"$lib/ccpp-bench" --maps thesis:1000:7 --out "$root/out/bench-thesis-1000" --jobs "$jobs" \
    --policies random,spiral,boustrophedon,spiral-bt,boustrophedon-bt,greedy,warnsdorff-bt,warnsdorff-rollout,dqn,dqn+safety,dqn-rollout,dqn-thesis
"$lib/ccpp-bench" --scenarios "$share/scenarios/basement.yaml" --cell-size 0.5 --jobs "$jobs" \
    --policies greedy,spiral-bt,warnsdorff-bt,warnsdorff-rollout,dqn+safety,dqn-rollout --curve-budgets '' --out "$root/out/bench-basement"
