#!/usr/bin/env bash
# The coverage benchmark. Expects scripts/env.sh sourced; results in out/bench-*/.
#   bash scripts/bench.sh          the thesis table (1000 held-out maps) and the robot-scale tables
#   bash scripts/bench.sh thesis   the thesis table only
#   bash scripts/bench.sh robot    the robot-scale tables only, and out/scale.png
# Games are split over JOBS processes (default: every core). The rollout planners take most of
# the time (dqn-rollout about 2 s a 10 x 10 game on one core); on the robot-scale maps
# warnsdorff-rollout plays 10 maps a family, and dqn-rollout none (hours).
# Held-out seeds: 7 for the thesis game, 11 for every robot-scale family; training uses others.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
lib=$root/ros2_ws/install/ccpp_learning/lib/ccpp_learning
share=$root/ros2_ws/install/ccpp_planner/share/ccpp_planner
jobs=${JOBS:-$(nproc)}
what=${1:-all}
classical=random,spiral,boustrophedon,spiral-bt,boustrophedon-bt,greedy,warnsdorff-bt
bench() { "$lib/ccpp-bench" --jobs "$jobs" --curve-budgets '' "$@"; }

if [[ $what == all || $what == thesis ]]; then
    "$lib/ccpp-bench" --maps thesis:1000:7 --out "$root/out/bench-thesis-1000" --jobs "$jobs" \
        --policies $classical,warnsdorff-rollout,dqn,dqn+safety,dqn-rollout,dqn-thesis,offline
fi
if [[ $what == all || $what == robot ]]; then
    # known-tour and known-tour-ties plan a tour at each target, 20-45 ms a step: about 40 s a
    # 32 x 32 garden each.
    robot=$classical,known-tour,known-tour-ties,dqn,dqn+safety,offline
    bench --maps garden:100:11:32 --policies $robot --out "$root/out/bench-garden-32"
    bench --maps field:50:11:48 --policies $robot --out "$root/out/bench-field-48"
    bench --maps rooms:50:11:40 --policies $robot --out "$root/out/bench-rooms-40"
    bench --scenarios "$share/scenarios/basement.yaml" --cell-size 0.5 --policies $robot \
        --out "$root/out/bench-basement"
    bench --maps garden:50:11:64 --policies $robot --out "$root/out/bench-garden-64"
    # warnsdorff-rollout takes about 45 s a 32 x 32 garden on one core (its four rollouts a
    # decision each play to the end): it plays the first 10 maps of each family, beside the
    # best online planners and offline on the same maps.
    rollout=warnsdorff-bt,warnsdorff-rollout,dqn+safety,offline
    bench --maps garden:10:11:32 --policies $rollout --out "$root/out/bench-rollout-garden-32"
    bench --maps field:10:11:48 --policies $rollout --out "$root/out/bench-rollout-field-48"
    bench --maps rooms:10:11:40 --policies $rollout --out "$root/out/bench-rollout-rooms-40"
    folders=()
    for family in thesis-1000 garden-32 rooms-40 field-48 basement garden-64; do
        [[ -f $root/out/bench-$family/results.json ]] && folders+=("$root/out/bench-$family")
    done
    python -m ccpp_learning.scale_plot "$root/out/scale.png" "${folders[@]}"
fi
