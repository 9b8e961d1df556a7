"""Privileged teachers for training: they see the true map, so no robot could run them.

`RolloutTeacher` is one step of policy improvement (Bertsekas' rollout algorithm) over a classical
planner: for each move it plays the planner to the end of the budget on the true map and takes the
move whose rollout covers most (fewest moves on ties). Training imitates it from what the sensor
revealed ("learning by cheating", Chen et al., CoRL 2019), and the DQN then learns on its own.

`TieBreakTeacher` is warnsdorff-ties (warnsdorff-bt, whose ties alone are settled by rollouts)
with its rollouts on the true map: everywhere but at a tie it makes warnsdorff-bt's own move, so
the student is asked to learn only the choices the robot's knowledge leaves open.

`teacher_for` and `rule_for` read ccpp-train-scale's teacher options: a teacher per map family or
size and a rule file per map family; `make_teacher` builds a planner teacher with its rule file.
"""

from pathlib import Path
import re
from typing import List, Optional, Sequence

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.grid import ACTION_STEPS, Cell, VISITED
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.play import play_out
from ccpp_planner.policies.registry import make_policy, takes_rule
from ccpp_planner.policies.rollout import WarnsdorffTiesPlanner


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

    def move_scores(self, known: np.ndarray, robot: Cell, budget_left: int,
                    only: Optional[Sequence[int]] = None) -> np.ndarray:
        """Return each move's score on the true map: cells covered minus `move_cost` per move.

        NaN for a move into an obstacle or off the map (the labels of ccpp_learning.scale_dagger),
        and for a move not in `only` where it is given (no rollout is played for it).
        """
        scores = np.full(4, np.nan)
        moves = [action for action in self.legal_moves(robot) if only is None or action in only]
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


class TieBreakTeacher(WarnsdorffTiesPlanner):
    """warnsdorff-ties with the privilege: its ties broken by warnsdorff-bt on the true map.

    On garden:10:21:32 (held-out seed 21) that takes the walk from warnsdorff-bt's 1.0507 moves
    per cell to 1.0126, where warnsdorff-ties, from what the robot knows, reaches 1.0160.
    """

    def __init__(self, obstacles: np.ndarray) -> None:
        super().__init__(0)
        self.rollout = RolloutTeacher(obstacles)

    def tie_scores(self, known: np.ndarray, robot: Cell, tied: List[int]) -> np.ndarray:
        return self.rollout.move_scores(known, robot, self.budget_left, tied)


def teacher_for(spec: str, shape: Sequence[int], map_id: str = '') -> str:
    """Return the teacher `spec` names for a map of `shape` and id `map_id`.

    `spec` is 'NAME', or a list of choices: 'KIND=NAME' for the maps of family KIND (the
    teacher may know the family; the student has to tell it by what it sees), then 'NAME@SIDE'
    for maps whose longer side is at most SIDE, the last choice for the rest
    ('rooms=known-tour,warnsdorff-rollout@10,warnsdorff-learned').
    """
    choices = [part.strip() for part in spec.split(',') if part.strip()]
    kind = re.match(r'[a-z_]*', map_id).group(0)  # type: ignore[union-attr]
    for choice in choices:
        family, _, name = choice.rpartition('=')
        if family and family == kind:
            return name
    by_size = [choice for choice in choices if '=' not in choice]
    if not by_size:
        raise ValueError(f'teacher {spec!r}: a NAME or NAME@SIDE for the maps no KIND= names')
    for choice in by_size:
        name, _, side = choice.partition('@')
        if not side or max(shape) <= int(side):
            return name
    return by_size[-1].partition('@')[0]


def rule_for(spec: str, map_id: str) -> str:
    """Return the rule file `spec` names for the map `map_id` ('KIND=FILE,...,FILE' or 'FILE').

    The teacher may know what the robot does not, the family of the map among them: the
    student has to tell a room from a garden by what it sees.
    """
    files = [part.strip() for part in spec.split(',') if part.strip()]
    rest = [part for part in files if '=' not in part]
    if len(rest) > 1 or any(not part.partition('=')[2] for part in files if '=' in part):
        raise ValueError(f'tie rule {spec!r}: KIND=FILE pairs and at most one FILE for the rest')
    kind = re.match(r'[a-z_]*', map_id).group(0)  # type: ignore[union-attr]
    for part in files:
        name, _, path = part.partition('=')
        if '=' in part and name == kind:
            return path
    return rest[0] if rest else ''


def make_teacher(name: str, rule: str = '') -> Policy:
    """Return the planner `name`, with the rule file `rule` where it takes one (else its own)."""
    return make_policy(name, **({'rule': Path(rule)} if rule and takes_rule(name) else {}))
