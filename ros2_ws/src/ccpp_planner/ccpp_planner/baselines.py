"""Classical online coverage planners: they see only what the sensor has revealed.

Every policy answers `act(known, robot, budget_left) -> action` for one game, where `known` is the
known map in thesis cell states. `POLICIES` is the registry the benchmark and the planner node
use; `register_policy` adds one (the DQN policies register themselves from ccpp_planner.dqn).
"""

import copy
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ccpp_planner.coverage_game import (ACTION_STEPS, CoverageGames, DOWN, FREE, LEFT, OBSTACLE,
                                        RIGHT, UP)
from ccpp_planner.planning import (action_towards, blocked_moves, Cell, is_open, onward_degree,
                                   path_to_nearest_unvisited, route_still_valid)


class Policy:
    """A coverage policy for one game at a time."""

    name = 'policy'

    def reset(self, known: np.ndarray, robot: Cell, budget_left: int) -> None:
        """Start a new game."""

    def act(self, known: np.ndarray, robot: Cell, budget_left: int) -> int:
        """Return the next action (index into coverage_game.ACTIONS)."""
        raise NotImplementedError

    def moved(self, action: int) -> None:
        """Take note that the robot made `action` without this policy choosing it.

        That happens on the first move of a rollout and when a rollout planner overrides its
        base: plans that assumed another move are void.
        """

    def clone(self) -> 'Policy':
        """Return an independent copy for simulated games (rollouts)."""
        return copy.deepcopy(self)

    @classmethod
    def act_together(cls, policies: Sequence['Policy'], known: np.ndarray, robots: np.ndarray,
                     budget_left: np.ndarray) -> np.ndarray:
        """Return one action per game, `policies[i]` deciding game i.

        The default asks each in turn; a policy whose decisions batch well (a network) overrides
        it.
        """
        return np.array([policy.act(known[i], (int(robots[i, 0]), int(robots[i, 1])),
                                    int(budget_left[i])) for i, policy in enumerate(policies)],
                        dtype=np.int64)


PolicyFactory = Callable[..., Policy]
POLICIES: Dict[str, PolicyFactory] = {}


def register_policy(name: str) -> Callable[[PolicyFactory], PolicyFactory]:
    """Register a policy factory under `name` (a class or function taking seed=...)."""
    def decorate(factory: PolicyFactory) -> PolicyFactory:
        POLICIES[name] = factory
        return factory
    return decorate


def make_policy(name: str, seed: int = 0, **options) -> Policy:
    """Build a registered policy; the DQN policies are loaded on first use."""
    if name not in POLICIES and name.startswith('dqn'):
        import ccpp_planner.dqn_policy  # noqa: F401  registers dqn, dqn-thesis, dqn+safety
    if name not in POLICIES:
        raise KeyError(f'unknown policy {name!r}; known: {", ".join(sorted(POLICIES))}')
    policy = POLICIES[name](seed=seed, **options)
    policy.name = name
    return policy


def neighbour(robot: Cell, action: int) -> Cell:
    """Return the cell one move away."""
    d_row, d_col = ACTION_STEPS[action]
    return robot[0] + int(d_row), robot[1] + int(d_col)


def is_unvisited_free(known: np.ndarray, cell: Cell) -> bool:
    """Return whether `cell` is inside and known free but not yet visited."""
    return is_open(known, cell) and known[cell] == FREE


TURN_LEFT = {UP: LEFT, LEFT: DOWN, DOWN: RIGHT, RIGHT: UP}
TURN_RIGHT = {v: k for k, v in TURN_LEFT.items()}
REVERSE = {UP: DOWN, DOWN: UP, LEFT: RIGHT, RIGHT: LEFT}


@register_policy('random')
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


class WarnsdorffPlanner(SpiralPlanner):
    """Warnsdorff's rule with backtracking: fewest onward cells first.

    Step onto the unvisited neighbour with the fewest onward unvisited or unknown neighbours;
    ties go left, straight, right, back (as the spiral turns).

    Warnsdorff's rule (1823, for the knight's tour) visits the cells that would otherwise become
    dead ends first, so fewer cells are left behind to be fetched later by a backtracking path.
    """

    def local_move(self, known, robot):
        best = None
        order = (TURN_LEFT[self.heading], self.heading, TURN_RIGHT[self.heading],
                 REVERSE[self.heading])
        for rank, action in enumerate(order):
            cell = neighbour(robot, action)
            if is_unvisited_free(known, cell):
                key = (onward_degree(known, cell, robot), rank)
                if best is None or key < best[0]:
                    best = (key, action)
        return None if best is None else best[1]


@register_policy('spiral')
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


@register_policy('boustrophedon')
def naive_boustrophedon(seed: int = 0) -> Policy:
    """Return the thesis' naive boustrophedon: no planning back to unfinished areas."""
    return BoustrophedonPlanner(seed, backtracking=False)


@register_policy('spiral-bt')
def backtracking_spiral(seed: int = 0) -> Policy:
    """Return the spiral with shortest-path backtracking to the nearest unvisited cell."""
    return SpiralPlanner(seed, backtracking=True)


@register_policy('warnsdorff-bt')
def backtracking_warnsdorff(seed: int = 0) -> Policy:
    """Return Warnsdorff's rule with shortest-path backtracking to the nearest unvisited cell."""
    return WarnsdorffPlanner(seed, backtracking=True)


@register_policy('boustrophedon-bt')
def backtracking_boustrophedon(seed: int = 0) -> Policy:
    """Return the boustrophedon with shortest-path backtracking (BA*-style)."""
    return BoustrophedonPlanner(seed, backtracking=True)


@register_policy('greedy')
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


def play_out(games: CoverageGames, policies: List[Policy]) -> None:
    """Step every game of `games` with its own policy (`policies[game]`) until all are over."""
    kind = type(policies[0])
    # Policies of one class decide together (a network batches its forward passes).
    decide = kind.act_together if all(type(p) is kind for p in policies) else Policy.act_together
    while not games.done.all():
        actions = np.zeros(games.batch, dtype=np.int64)
        live = np.flatnonzero(~games.done)
        actions[live] = decide([policies[game] for game in live], games.known[live],
                               games.robot[live], games.budget_left[live])
        games.step(actions)


class RolloutPlanner(Policy):
    """One step of rollout (Bertsekas' rollout algorithm) over a base planner, on the known map.

    For each move onto a cell not known to be an obstacle, a simulated game starts from what the
    robot knows, with every unknown cell taken as free (the optimistic belief), makes the move and
    lets the base planner play on, with the robot's own sensing window, until that belief is
    covered or the budget is spent. The move whose rollout covers most, with the fewest moves, is
    taken; on a tie the base planner's own move. It needs nothing the robot does not know: four
    rollouts per decision, 4–5 ms on a 10 x 10 map and 50 ms on the basement map (one core)
    over warnsdorff-bt, against some 10 µs for the base planner. The base is any registered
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

    def move_scores(self, known: np.ndarray, robot: Cell, budget_left: int) -> np.ndarray:
        """Return each move's rollout score: cells covered minus `move_cost` per move.

        NaN for a move onto a known obstacle or off the map. The scores are what `act` ranks;
        training uses them as labels of the moves that are best (ccpp_planner.dagger).
        """
        rows, cols = known.shape
        if self.games is None or (self.games.rows, self.games.cols) != (rows, cols):
            self.games = CoverageGames(4, rows, cols, self.radius)
        games, belief = self.games, known == OBSTACLE
        moves = np.flatnonzero(~blocked_moves(known, robot)).tolist()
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


@register_policy('warnsdorff-rollout')
def warnsdorff_rollout(seed: int = 0) -> Policy:
    """Return one step of rollout over warnsdorff-bt on the known map (unknown cells free)."""
    return RolloutPlanner('warnsdorff-bt', seed)


CLASSICAL_POLICIES: Tuple[str, ...] = ('random', 'spiral', 'boustrophedon', 'spiral-bt',
                                       'boustrophedon-bt', 'greedy', 'warnsdorff-bt',
                                       'warnsdorff-rollout')
