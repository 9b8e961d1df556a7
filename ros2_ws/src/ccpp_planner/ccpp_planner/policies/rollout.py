"""Rollout planners: one step of lookahead over a base planner on the known map.

* ``warnsdorff-rollout`` — every move ranked by a rollout of warnsdorff-bt.
* ``warnsdorff-ties`` — warnsdorff-bt's own move, and the rollout only where its rule ties.
* ``dqn-rollout`` — every move ranked by a rollout of the network with its safety layer.
"""

from typing import List, Optional, Sequence

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.grid import Cell, OBSTACLE
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.classical import WarnsdorffPlanner
from ccpp_planner.policies.play import play_out
from ccpp_planner.policies.registry import make_policy


class RolloutPlanner(Policy):
    """One step of rollout (Bertsekas' rollout algorithm) over a base planner, on the known map.

    For each move onto a cell not known to be an obstacle, a simulated game starts from what the
    robot knows, with every unknown cell taken as free (the optimistic belief), makes the move and
    lets the base planner play on, with the robot's own sensing window, until that belief is
    covered or the budget is spent. The move whose rollout covers most, with the fewest moves, is
    taken; on a tie the base planner's own move. It needs nothing the robot does not know: four
    rollouts per decision (decision times: docs/benchmark.md). The base is any registered
    policy (`options` go to its factory); `dqn-rollout` uses the network with its safety layer.
    """

    def __init__(self, base: str = 'warnsdorff-bt', seed: int = 0, radius: int = 2,
                 move_cost: float = 1e-3, **options) -> None:
        self.radius, self.move_cost = radius, move_cost
        self.own = make_policy(base, seed, **options)
        self.rollouts = [self.own.clone() for _ in range(4)]
        self.games: Optional[CoverageGames] = None

    def reset(self, known, robot, budget_left):
        self.own.reset(known, robot, budget_left)

    def move_scores(self, known: np.ndarray, robot: Cell, budget_left: int,
                    only: Optional[Sequence[int]] = None) -> np.ndarray:
        """Return each move's rollout score: cells covered minus `move_cost` per move.

        NaN for a move onto a known obstacle or off the map, and for a move not in `only` where
        it is given (no rollout is played for it). The scores are what `act` ranks; training
        uses them as labels of the moves that are best (ccpp_learning.dagger).
        """
        rows, cols = known.shape
        if self.games is None or (self.games.rows, self.games.cols) != (rows, cols):
            self.games = CoverageGames(4, rows, cols, self.radius)
        games, belief = self.games, known == OBSTACLE
        moves = [action for action in np.flatnonzero(~blocked_moves(known, robot)).tolist()
                 if only is None or action in only]
        for action in range(4):
            games.reset_game(action, belief, robot, budget_left if action in moves else 0, known)
        games.step(np.arange(4))
        for action in moves:
            cell = (int(games.robot[action, 0]), int(games.robot[action, 1]))
            self.rollouts[action].reset(games.known[action], cell,
                                        int(games.budget_left[action]))
            self.rollouts[action].moved(action)
        play_out(games, self.rollouts)
        scores = np.full(4, np.nan)
        scores[moves] = (games.covered - self.move_cost * games.moves)[moves]
        return scores

    def act(self, known, robot, budget_left):
        own = self.own.act(known, robot, budget_left)
        moves = np.flatnonzero(~blocked_moves(known, robot)).tolist()
        if len(moves) < 2:
            return own
        score = self.move_scores(known, robot, budget_left)
        best = max(moves, key=lambda action: score[action])
        if own in moves and score[own] >= score[best]:
            return own
        self.own.moved(best)  # the base planner follows the rollout's move from here
        return best


def warnsdorff_rollout(seed: int = 0) -> Policy:
    """Return one step of rollout over warnsdorff-bt on the known map (unknown cells free)."""
    return RolloutPlanner('warnsdorff-bt', seed)


class WarnsdorffTiesPlanner(WarnsdorffPlanner):
    """warnsdorff-bt whose ties alone are broken by one step of rollout on the known map.

    Where two or more unvisited neighbours have the same fewest onward cells (15 to 20 % of its
    local moves), each is scored as warnsdorff-rollout scores a move: warnsdorff-bt played on
    from it, unknown cells taken as free. Everywhere else it is warnsdorff-bt, so the rollout's
    optimism never overrides Warnsdorff's rule, only settles what the rule leaves open
    (docs/benchmark.md section 1b). It needs nothing the robot does not know; a tie costs one
    rollout a tied move.
    """

    def __init__(self, seed: int = 0) -> None:
        super().__init__(seed, backtracking=True)
        self.scorer = RolloutPlanner('warnsdorff-bt', seed)
        self.budget_left = 0
        self.ties = 0

    def act(self, known, robot, budget_left):
        self.budget_left = budget_left
        return super().act(known, robot, budget_left)

    def tie_scores(self, known: np.ndarray, robot: Cell, tied: List[int]) -> np.ndarray:
        """Return the score of each move in `tied`: the higher, the better."""
        return self.scorer.move_scores(known, robot, self.budget_left, tied)

    def settle_tie(self, tied, known, robot):
        self.ties += 1
        scores = self.tie_scores(known, robot, tied)
        # The rollout's best; among equal rollouts the first in warnsdorff-bt's own order.
        return max(tied, key=lambda action: scores[action])


def warnsdorff_ties(seed: int = 0) -> Policy:
    """Return warnsdorff-bt with its ties broken by rollouts on the known map."""
    return WarnsdorffTiesPlanner(seed)


def dqn_rollout(seed: int = 0, model=None) -> Policy:
    """Return one step of rollout over dqn+safety on the known map (unknown cells free).

    The learned planner with the lookahead of warnsdorff-rollout: the same four simulated games
    per decision, played on by the network with its safety layer instead of warnsdorff-bt.
    """
    return RolloutPlanner('dqn+safety', seed, model=model)
