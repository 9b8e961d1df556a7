"""Play a tour planned one decision late against one planned on the present map.

A known-tour plan takes tens of milliseconds (docs/benchmark.md, "ccpp v4"). The planner node
makes it while the robot drives its last move, from the cell it drives to, on the map it had
when it chose that move (ccpp_planner.runtime.plan_worker): the tour planned one decision late,
the planners' default (`KnownTourPlanner(late=True)`, the v4 observation's `late`). This study
plays, on the games of `ccpp-bench --maps SPEC` (or the basement scenarios), either `dqn+safety`
with a v4 model or `known-tour` itself, planned late or, with `--fresh`, on the present map, and
prints moves per reachable cell game by game (inf: not complete):

    python scripts/stale_tour.py --model ccpp_v4_tour.pt --maps rooms:10:21:40
    python scripts/stale_tour.py --policy known-tour --maps basement --fresh

A study script, not a command of the suite.
"""

import argparse
from pathlib import Path
import time

import numpy as np

from ccpp_planner.game.maps import load_scenarios, parse_map_spec
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.dqn import dqn_safety
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.tour import KnownTourPlanner

BASEMENT = Path('ros2_ws/src/ccpp_planner/scenarios/basement.yaml')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--maps', required=True, help="a ccpp-bench map spec, or 'basement'")
    parser.add_argument('--model', help='a v4 policy file or shipped model name (dqn+safety)')
    parser.add_argument('--policy', choices=['dqn+safety', 'known-tour'], default='dqn+safety')
    parser.add_argument('--fresh', action='store_true', help='plan on the present map')
    args = parser.parse_args()
    if args.policy == 'dqn+safety' and not args.model:
        parser.error('dqn+safety needs --model (a ccpp v4 network)')
    episodes = (load_scenarios(BASEMENT, 0.5) if args.maps == 'basement'
                else parse_map_spec(args.maps))
    began = time.time()
    per_cell = []
    for episode in episodes:
        policy: Policy
        if args.policy == 'known-tour':
            policy = KnownTourPlanner(late=not args.fresh)
        else:
            policy = dqn_safety(model=args.model)
            if not hasattr(policy.observation, 'late'):  # type: ignore[attr-defined]
                parser.error(f'{args.model} has no tour feature (not a ccpp v4 network)')
            policy.observation.late = not args.fresh  # type: ignore[attr-defined]
        result = play_episode(policy, episode)
        per_cell.append(result.moves / max(result.reachable - 1, 1) if result.complete
                        else float('inf'))
    print(f"{args.maps} {args.policy} {args.model or ''} {'fresh' if args.fresh else 'late'}: "
          f'mean {np.mean(per_cell):.4f}, games {[round(x, 4) for x in per_cell]}, '
          f'{time.time() - began:.0f} s', flush=True)


if __name__ == '__main__':
    main()
