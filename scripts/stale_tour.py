"""Play a tour planned one decision late: what a planner thread would have ready in time.

A ccpp v4 decision plans a known-tour of the known map (tens of milliseconds, docs/benchmark.md
"ccpp v4"). A node could make that plan while the robot drives its last move, from the cell it
is driving to, on the map it had when it chose that move. This study plays exactly that plan:
at each decision the tour is planned on the previous decision's known map (the robot's present
cell counted visited), so the newest sensing is not in it. It plays, on the games of
`ccpp-bench --maps SPEC` (or the basement scenarios), either `dqn+safety` with a v4 model whose
tour feature is made so, or `known-tour` itself so planned, and prints moves per reachable cell
game by game (inf: not complete):

    python scripts/stale_tour.py --model ccpp_v4_tour.pt --maps rooms:10:21:40
    python scripts/stale_tour.py --policy known-tour --maps basement
    python scripts/stale_tour.py --model runs/v4-blend-0.5/policy.pt --maps rooms:3:21:40 --fresh

`--fresh` plays the registered planners unchanged, so their games are those of ccpp-bench (a
check of this script). A study script, not a command of the suite: the node plans on the
present map.
"""

import argparse
from pathlib import Path
import time
from typing import Optional

import numpy as np

from ccpp_planner.dqn import observation
from ccpp_planner.game.grid import FREE, VISITED
from ccpp_planner.game.maps import load_scenarios, parse_map_spec
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.dqn import dqn_safety
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.tour import KnownTourPlanner

BASEMENT = Path('ros2_ws/src/ccpp_planner/scenarios/basement.yaml')


def one_decision_late(previous: Optional[np.ndarray], known: np.ndarray, robot) -> np.ndarray:
    """Return the map a plan made during the last move would have seen, from `robot` on."""
    seen = (known if previous is None or previous.shape != known.shape else previous).copy()
    if seen[robot] == FREE:
        seen[robot] = VISITED
    return seen


class LateKnownTour(KnownTourPlanner):
    """known-tour planning on the previous decision's known map."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.previous: Optional[np.ndarray] = None

    def reset(self, known, robot, budget_left):
        super().reset(known, robot, budget_left)
        self.previous = None

    def act(self, known, robot, budget_left):
        seen = one_decision_late(self.previous, known, robot)
        self.previous = known.copy()
        return super().act(seen, robot, budget_left)


def late_tour(self, game: int) -> LateKnownTour:
    """TourObservation.tour with late planners: the v4 feature is then planned late too."""
    while len(self.tours) <= game:
        self.tours.append(LateKnownTour(horizon=self.TOUR_HORIZON))
    return self.tours[game]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--maps', required=True, help="a ccpp-bench map spec, or 'basement'")
    parser.add_argument('--model', help='a v4 policy file or shipped model name (dqn+safety)')
    parser.add_argument('--policy', choices=['dqn+safety', 'known-tour'], default='dqn+safety')
    parser.add_argument('--fresh', action='store_true', help='plan on the present map')
    args = parser.parse_args()
    if args.policy == 'dqn+safety' and not args.model:
        parser.error('dqn+safety needs --model (a ccpp v4 network)')
    if not args.fresh:
        # Only this process: the v4 observation's planners become late ones (a fresh policy,
        # so fresh planners, each game).
        observation.TourObservation.tour = late_tour  # type: ignore[method-assign]
    episodes = (load_scenarios(BASEMENT, 0.5) if args.maps == 'basement'
                else parse_map_spec(args.maps))
    began = time.time()
    per_cell = []
    for episode in episodes:
        policy: Policy
        if args.policy == 'known-tour':
            policy = KnownTourPlanner() if args.fresh else LateKnownTour()
        else:
            policy = dqn_safety(model=args.model)
        result = play_episode(policy, episode)
        per_cell.append(result.moves / max(result.reachable - 1, 1) if result.complete
                        else float('inf'))
    print(f"{args.maps} {args.policy} {args.model or ''} {'fresh' if args.fresh else 'late'}: "
          f'mean {np.mean(per_cell):.4f}, games {[round(x, 4) for x in per_cell]}, '
          f'{time.time() - began:.0f} s', flush=True)


if __name__ == '__main__':
    main()
