"""Classical online coverage planners: they see only what the sensor has revealed.

Every policy answers `act(known, robot, budget_left) -> action` for one game, where `known` is the
known map in thesis cell states. The registry (ccpp_planner.policies.registry) names them.
"""

from typing import List, Optional

import numpy as np

from ccpp_planner.game.grid import Cell, DOWN, FREE, LEFT, neighbour, RIGHT, UP
from ccpp_planner.game.search import (action_towards, is_open, onward_degree,
                                      path_to_nearest_unvisited, route_still_valid)
from ccpp_planner.policies.base import Policy


def is_unvisited_free(known: np.ndarray, cell: Cell) -> bool:
    """Return whether `cell` is inside and known free but not yet visited."""
    return is_open(known, cell) and known[cell] == FREE


TURN_LEFT = {UP: LEFT, LEFT: DOWN, DOWN: RIGHT, RIGHT: UP}
TURN_RIGHT = {v: k for k, v in TURN_LEFT.items()}
REVERSE = {UP: DOWN, DOWN: UP, LEFT: RIGHT, RIGHT: LEFT}


def turn_order(heading: int) -> tuple:
    """Return the four moves as turns from `heading`: left, straight, right, back."""
    return TURN_LEFT[heading], heading, TURN_RIGHT[heading], REVERSE[heading]


class RandomPolicy(Policy):
    """Uniformly random moves (bumps included), the thesis' weakest baseline."""

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, known, robot, budget_left):
        return int(self.rng.integers(4))


class BacktrackingPlanner(Policy):
    """A local motion rule plus, when it is stuck, the shortest path to the nearest unvisited cell.

    Subclasses give `local_move`: an action onto an unvisited free neighbour, or None when stuck.
    Without backtracking (the thesis' naive planners) a stuck robot keeps to its rule over
    visited cells instead.
    """

    def __init__(self, seed: int = 0, backtracking: bool = True) -> None:
        self.backtracking = backtracking
        self.rng = np.random.default_rng(seed)
        self.heading = UP
        self.route: List[Cell] = []

    def reset(self, known, robot, budget_left):
        self.heading = UP
        self.route = []

    def moved(self, action):
        self.heading = action
        self.route = []

    def local_move(self, known: np.ndarray, robot: Cell) -> Optional[int]:
        raise NotImplementedError

    def stuck_move(self, known: np.ndarray, robot: Cell) -> int:
        """Move of a naive planner that has no unvisited neighbour: its rule over visited cells."""
        raise NotImplementedError

    def act(self, known, robot, budget_left):
        if self.route and (self.route[0] == robot):
            self.route.pop(0)
        action: Optional[int]
        if self.route and route_still_valid(known, robot, self.route):
            action = action_towards(robot, self.route[0])
        else:
            self.route = []
            action = self.local_move(known, robot)
            if action is None and self.backtracking:
                first = [self.heading] + [a for a in range(4) if a != self.heading]
                path = path_to_nearest_unvisited(known, robot, first)
                if path is not None:
                    self.route = path
                    action = action_towards(robot, path[0])
            if action is None:
                action = self.stuck_move(known, robot)
        self.heading = action
        return action


class BoustrophedonPlanner(BacktrackingPlanner):
    """Back-and-forth sweeps along columns: down/up, then one cell sideways (BA*-style)."""

    def __init__(self, seed: int = 0, backtracking: bool = True) -> None:
        super().__init__(seed, backtracking)
        self.sweep, self.side = DOWN, RIGHT

    def reset(self, known, robot, budget_left):
        super().reset(known, robot, budget_left)
        self.sweep, self.side = DOWN, RIGHT

    def local_move(self, known, robot):
        order = [self.sweep, REVERSE[self.sweep], self.side, REVERSE[self.side]]
        for action in order:
            if is_unvisited_free(known, neighbour(robot, action)):
                if action in (LEFT, RIGHT):
                    self.side = action
                    self.sweep = REVERSE[self.sweep]
                elif action != self.sweep:
                    self.sweep = action
                return action
        return None

    def stuck_move(self, known, robot):
        # Naive: keep sweeping over visited cells; turn the sweep around at the ends.
        for action in (self.sweep, self.side, REVERSE[self.side]):
            if is_open(known, neighbour(robot, action)):
                if action in (LEFT, RIGHT):
                    self.sweep = REVERSE[self.sweep]
                return action
        self.side = REVERSE[self.side]
        self.sweep = REVERSE[self.sweep]
        return self.sweep


class SpiralPlanner(BacktrackingPlanner):
    """An inward spiral with backtracking: keep the covered area or the wall on the left.

    Preference: left, straight, right onto unvisited cells; stuck, the nearest unvisited cell.
    """

    def reset(self, known, robot, budget_left):
        super().reset(known, robot, budget_left)
        self.heading = RIGHT

    def local_move(self, known, robot):
        for action in (TURN_LEFT[self.heading], self.heading, TURN_RIGHT[self.heading]):
            if is_unvisited_free(known, neighbour(robot, action)):
                return action
        return None

    def stuck_move(self, known, robot):
        # Reached only when nothing unvisited is in reach: the game is then complete.
        return self.heading


def fewest_onward_moves(known: np.ndarray, robot: Cell, order) -> List[int]:
    """Return Warnsdorff's moves, in `order`: onto the unvisited neighbours of fewest onward cells.

    [] when no unvisited free neighbour is left.
    """
    degrees = [(onward_degree(known, neighbour(robot, action), robot), action)
               for action in order if is_unvisited_free(known, neighbour(robot, action))]
    fewest = min((degree for degree, _ in degrees), default=None)
    return [action for degree, action in degrees if degree == fewest]


class WarnsdorffPlanner(SpiralPlanner):
    """Warnsdorff's rule with backtracking: fewest onward cells first.

    Step onto the unvisited neighbour with the fewest onward unvisited or unknown neighbours;
    ties go left, straight, right, back (as the spiral turns).

    Warnsdorff's rule (1823, for the knight's tour) visits the cells that would otherwise become
    dead ends first, so fewer cells are left behind to be fetched later by a backtracking path.
    """

    def local_move(self, known, robot):
        tied = fewest_onward_moves(known, robot, turn_order(self.heading))
        if not tied:
            return None
        return tied[0] if len(tied) == 1 else self.settle_tie(tied, known, robot)

    def settle_tie(self, tied: List[int], known: np.ndarray, robot: Cell) -> int:
        """Return the move among `tied` (in the order left, straight, right, back): the first."""
        return tied[0]


class OutwardSpiralPolicy(Policy):
    """The thesis' naive spiral: square legs of 1, 1, 2, 2, 3, 3, ... cells out from the start.

    A leg that meets a known obstacle or the border ends early and the spiral turns; it never
    plans back to unfinished areas.
    """

    def __init__(self, seed: int = 0) -> None:
        self.reset(None, (0, 0), 0)

    def reset(self, known, robot, budget_left):
        self.heading, self.leg_length, self.leg_done, self.legs = RIGHT, 1, 0, 0

    def act(self, known, robot, budget_left):
        for _ in range(4):
            if self.leg_done < self.leg_length and is_open(known, neighbour(robot, self.heading)):
                break
            self.heading = TURN_LEFT[self.heading]
            self.leg_done = 0
            self.legs += 1
            self.leg_length += self.legs % 2 == 0
        self.leg_done += 1
        return self.heading


def naive_boustrophedon(seed: int = 0) -> Policy:
    """Return the thesis' naive boustrophedon: no planning back to unfinished areas."""
    return BoustrophedonPlanner(seed, backtracking=False)


def backtracking_spiral(seed: int = 0) -> Policy:
    """Return the spiral with shortest-path backtracking to the nearest unvisited cell."""
    return SpiralPlanner(seed, backtracking=True)


def backtracking_warnsdorff(seed: int = 0) -> Policy:
    """Return Warnsdorff's rule with shortest-path backtracking to the nearest unvisited cell."""
    return WarnsdorffPlanner(seed, backtracking=True)


def backtracking_boustrophedon(seed: int = 0) -> Policy:
    """Return the boustrophedon with shortest-path backtracking (BA*-style)."""
    return BoustrophedonPlanner(seed, backtracking=True)


class GreedyFrontierPolicy(Policy):
    """Greedy nearest-frontier: step along the shortest known path to the nearest unvisited cell.

    Ties between equally near cells go to the current heading, so straight runs are kept.
    With nothing unvisited in reach it moves towards nothing and bumps in place (the game ends
    soon after: every reachable cell is then visited).
    """

    def __init__(self, seed: int = 0) -> None:
        self.heading = UP

    def reset(self, known, robot, budget_left):
        self.heading = UP

    def moved(self, action):
        self.heading = action

    def act(self, known, robot, budget_left):
        first = [self.heading] + [a for a in range(4) if a != self.heading]
        path = path_to_nearest_unvisited(known, robot, first)
        if path is None:
            return self.heading
        self.heading = action_towards(robot, path[0])
        return self.heading
