"""Privileged teachers for training: they see the true map, so no robot could run them.

`RolloutTeacher` is one step of policy improvement (Bertsekas' rollout algorithm) over a classical
planner: for each move it plays the planner to the end of the budget on the true map and takes the
move whose rollout covers most (fewest moves on ties). Training imitates it from what the sensor
revealed ("learning by cheating", Chen et al., CoRL 2019), and the DQN then learns on its own.

`TieBreakTeacher` is warnsdorff-bt whose ties alone are settled that way: where two or more
unvisited neighbours have the same fewest onward cells, the one whose rollout on the true map
covers the area in the fewest moves. Everywhere else it makes warnsdorff-bt's own move, so the
student is asked to learn only the choices the robot's knowledge leaves open.
"""

from typing import List

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.grid import ACTION_STEPS, Cell, neighbour, VISITED
from ccpp_planner.game.search import onward_degree
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.classical import (is_unvisited_free, REVERSE, TURN_LEFT, TURN_RIGHT,
                                             WarnsdorffPlanner)
from ccpp_planner.policies.play import play_out
from ccpp_planner.policies.registry import make_policy


class RolloutTeacher(Policy):
    """One-step lookahead over rollouts of `base` on the true `obstacles` map."""

    def __init__(self, obstacles: np.ndarray, base: str = 'warnsdorff-bt',
                 move_cost: float = 1e-3) -> None:
        self.obstacles = np.asarray(obstacles, dtype=bool)
        rows, cols = self.obstacles.shape
        # The rollouts sense the whole map: the teacher knows every cell.
        self.games = CoverageGames(4, rows, cols, radius=max(rows, cols))
        self.base = [make_policy(base) for _ in range(4)]
        self.move_cost = move_cost

    def legal_moves(self, robot: Cell) -> List[int]:
        rows, cols = self.obstacles.shape
        moves = []
        for action, (d_row, d_col) in enumerate(ACTION_STEPS.tolist()):
            row, col = robot[0] + d_row, robot[1] + d_col
            if 0 <= row < rows and 0 <= col < cols and not self.obstacles[row, col]:
                moves.append(action)
        return moves

    def move_scores(self, known: np.ndarray, robot: Cell, budget_left: int) -> np.ndarray:
        """Return each move's score on the true map: cells covered minus `move_cost` per move.

        NaN for a move into an obstacle or off the map (the labels of ccpp_learning.scale_dagger).
        """
        scores = np.full(4, np.nan)
        moves = self.legal_moves(robot)
        if moves:
            score = self._rollouts(known, robot, budget_left, moves)
            scores[moves] = score[moves]
        return scores

    def act(self, known, robot, budget_left):
        moves = self.legal_moves(robot)
        if not moves:
            return 0
        score = self._rollouts(known, robot, budget_left, moves)
        return max(moves, key=lambda action: score[action])

    def _rollouts(self, known: np.ndarray, robot: Cell, budget_left: int,
                  moves: List[int]) -> np.ndarray:
        games, visited = self.games, known == VISITED
        for action in range(4):
            games.reset_game(action, self.obstacles, robot, budget_left if action in moves else 0)
            games.known[action][visited] = VISITED
            games.covered[action] = int(visited.sum())
            self.base[action].reset(games.known[action], robot, budget_left)
            self.base[action].moved(action)  # its first move is the one under test
        games.step(np.arange(4))
        play_out(games, self.base)
        return games.covered - self.move_cost * games.moves


class TieBreakTeacher(WarnsdorffPlanner):
    """warnsdorff-bt with its ties broken by a rollout of warnsdorff-bt on the true `obstacles`.

    On 3 gardens of garden:3:21:32 (held-out seed 21) 428 of 2758 local moves were ties, and
    breaking them this way took the walk from 1.034 to 1.014 moves per cell: the most a student
    that learns the ties could gain there.
    """

    def __init__(self, obstacles: np.ndarray) -> None:
        super().__init__(0, backtracking=True)
        self.rollout = RolloutTeacher(obstacles)
        self.budget_left = 0
        self.ties = 0

    def act(self, known, robot, budget_left):
        self.budget_left = budget_left
        return super().act(known, robot, budget_left)

    def local_move(self, known, robot):
        order = (TURN_LEFT[self.heading], self.heading, TURN_RIGHT[self.heading],
                 REVERSE[self.heading])
        candidates = [(onward_degree(known, neighbour(robot, action), robot), rank, action)
                      for rank, action in enumerate(order)
                      if is_unvisited_free(known, neighbour(robot, action))]
        if not candidates:
            return None
        fewest = min(degree for degree, _, _ in candidates)
        tied = [c for c in candidates if c[0] == fewest]
        if len(tied) == 1:
            return tied[0][2]
        self.ties += 1
        scores = self.rollout.move_scores(known, robot, self.budget_left)
        # The rollout's best; among equal rollouts warnsdorff-bt's own order.
        return max(tied, key=lambda c: (scores[c[2]], -c[1]))[2]
