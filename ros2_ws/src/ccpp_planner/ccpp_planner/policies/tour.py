"""known-tour: a tour of the known map's nearest unvisited cells, replanned at each target.

The robot knows its map only as far as the sensor has reached. Warnsdorff's rule looks one cell
ahead; this planner looks `horizon` cells ahead. It takes the `horizon` unvisited known free
cells nearest to the robot (breadth-first over the known traversable cells), orders them by an
open travelling-salesman path from the robot with shortest-path distances over those cells
(LKH-3, `ccpp_planner.game.tsp`), and drives to the first cell of that path. It holds that
target until it is reached, and plans again then, or as soon as the route is void: an obstacle
appeared on it, or the target was covered on the way.

Holding the target matters: replanned every move, the nearest-cells set shifts with the robot
and the first city can swing between two sides of it, so the robot dithers on the spot.

The horizon matters too. With 40 cells the tour spans a thin band of the known map and leaves
ragged edges behind on open lawns; with 160 it is the strongest planner here on cluttered floors
and still behind warnsdorff-bt on lawns (docs/benchmark.md, "known-tour"). It uses only what
the robot knows; a plan takes tens of milliseconds and comes once per target.

It plans one decision late (`late`, the default since 2026-12-22): each decision follows the
route planned on the previous decision's known map, with the cell the robot drove to counted
visited. That is the plan a robot can make while it drives the move, so that its decision costs
no planning: `heading_for` begins it on a worker (a process, `ccpp_planner.runtime.plan_worker`)
as soon as the move is chosen; without one, or when the robot did not reach the cell, `act`
makes the same plan itself. Planned late the tour also needs fewer moves: on the held-out rooms
1.0463 against 1.0535 (44 better, 5 worse), fields 1.0515 against 1.0702 (15 / 5), gardens
1.0480 against 1.0533 (19 / 11), level on indoor floors (docs/benchmark.md, "A tour planned one
decision late"). `late=False` plans on the present map, as before.

`known-tour-ties` is the same planner with the ties of its tour settled by Warnsdorff's rule. On a
grid many tours are as short as the one LKH returns, and they begin with different moves: sweep a
strip up or down, take this pocket now or on the way back. A plan's tied first cities are those
that a 2-opt or or-opt change of the planned order brings to the front at no extra length
(`TourPlan.tied`). Where the tied first moves include unvisited neighbours and the plan's own move
is not among those of them with the fewest onward cells, the planner takes the first of those
instead, and plans again from there: like warnsdorff-bt, it covers the cell that would otherwise
become a dead end first.

`ties='learned'` settles the same ties by a weighted sum of tie_rule.TIE_FEATURES, with
`tour_first` marking the plan's own move; `ccpp-train-ties --planner known-tour-ties` searches
its weights on whole games, starting from known-tour-ties' own moves (`warnsdorff_tour_rule`).
A study tool, not a registered planner: the rule it found was level with known-tour-ties on
the tuning floors (docs/benchmark.md, "Tried: a learned rule for the tour's ties").
"""

from collections import deque
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Dict, List, NamedTuple, Optional, Sequence

import numpy as np
from scipy.sparse.csgraph import shortest_path

from ccpp_planner.game.grid import ACTION_STEPS, Cell, FREE, neighbour, UP, VISITED
from ccpp_planner.game.search import action_towards, route_still_valid
from ccpp_planner.game.tsp import grid_graph, solve_open_path
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.classical import fewest_onward_moves, is_unvisited_free
from ccpp_planner.policies.tie_rule import load_rule, TIE_FEATURES, tie_features

STEPS = [tuple(step) for step in ACTION_STEPS.tolist()]
PLAN_TIMEOUT = 5.0
"Seconds a decision waits for the worker's plan before it makes the plan itself."
TIE_RULES = ('plan', 'warnsdorff', 'learned')
("How a planner settles its tour's ties: LKH's own first city, Warnsdorff's rule among them, or "
 'a learned rule (a weighted sum of tie_rule.TIE_FEATURES).')
TOUR_FIRST = TIE_FEATURES.index('tour_first')


class TourPlan(NamedTuple):
    """A fresh plan: the route to the tour's first city and those to its tied first cities."""

    route: List[Cell]
    'The route (robot excluded) to the first city of the tour; [] when nothing is in reach.'
    tied: List[Cell]
    'The first cells of the routes to the other cities that begin a tour as short.'


def known_distances(traversable: np.ndarray, cities: List[Cell]) -> np.ndarray:
    """Return the shortest 4-connected path lengths between `cities` over `traversable` cells.

    scipy's compiled breadth-first search (unweighted Dijkstra) from each city: a plan's 161
    cities on a 64 x 64 map take tens of milliseconds.
    """
    cells = np.argwhere(traversable)
    index = np.full(traversable.shape, -1, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    city_index = [int(index[city]) for city in cities]
    distances = shortest_path(grid_graph(cells), method='D', unweighted=True, indices=city_index)
    return np.round(distances[:, city_index]).astype(np.int64)


def one_decision_late(previous: Optional[np.ndarray], known: np.ndarray,
                      robot: Cell) -> np.ndarray:
    """Return the map a plan made during the last move saw: `previous`, `robot`'s cell visited.

    Without a previous map of the same shape (the first decision), the present one.
    """
    seen = (known if previous is None or previous.shape != known.shape else previous).copy()
    if seen[robot] == FREE:
        seen[robot] = VISITED
    return seen


class Ahead(NamedTuple):
    """The next decision's route, begun while the robot drives to `cell`."""

    cell: Cell
    seen: np.ndarray
    'The map it is planned on (one_decision_late).'
    route: Optional[List[Cell]]
    'The held route, still valid there; None: a fresh plan (a TourPlan) is on its way.'
    plan: Optional[Future]


class KnownTourPlanner(Policy):
    """Drive to the first cell of an open tour through the `horizon` nearest unvisited cells."""

    def __init__(self, seed: int = 0, horizon: int = 160, trials: int = 5,
                 late: bool = True, ties: str = 'plan', rule: Optional[Path] = None,
                 weights: Optional[Sequence[float]] = None) -> None:
        if ties not in TIE_RULES:
            raise ValueError(f'known-tour ties must be one of {", ".join(TIE_RULES)}, '
                             f'not {ties!r}')
        if horizon < 1:
            raise ValueError(f'known-tour horizon must be at least 1 cell, not {horizon}')
        if trials < 1:
            raise ValueError(f'known-tour trials must be at least 1, not {trials}')
        try:
            import elkai  # noqa: F401  (LKH-3; checked here so a node fails at start, not mid-run)
        except ImportError as error:
            raise RuntimeError(f'known-tour needs the elkai package (pip install elkai): {error}')
        self.horizon, self.trials, self.seed = horizon, trials, seed + 1  # LKH's seed is >= 1
        self.late = late
        self.ties = ties
        self.weights: Optional[np.ndarray] = None
        if ties == 'learned':
            if weights is not None:
                self.weights = np.asarray(weights, dtype=float)
            elif rule is not None:
                self.weights = load_rule(Path(rule)).weights
            else:
                raise ValueError("known-tour ties learned: give the rule's weights or its file")
            if self.weights.shape != (len(TIE_FEATURES),):
                raise ValueError(f'known-tour tie weights: {len(TIE_FEATURES)} expected, '
                                 f'not {self.weights.shape}')
        self.left_behind_too = bool(self.weights is not None
                                    and self.weights[TIE_FEATURES.index('left_behind')])
        self.heading = UP  # the robot's last move: the turn features of a learned rule
        self.route: List[Cell] = []
        self.previous: Optional[np.ndarray] = None  # late: the known map of the last decision
        self.ahead: Optional[Ahead] = None

    @property
    def plans_ahead(self) -> bool:
        return self.late

    def __getstate__(self) -> dict:
        # A plan on its way belongs to this game only; a copy (a rollout's) plans its own.
        return dict(self.__dict__, ahead=None)

    def reset(self, known, robot, budget_left):
        self.route, self.previous, self.ahead = [], None, None
        self.heading = UP

    def moved(self, action):
        self.route, self.ahead = [], None
        self.heading = action

    def act(self, known, robot, budget_left):
        if not self.late:
            plan = self.follow(known, robot)
        else:
            ahead, self.ahead = self.ahead, None
            if ahead is not None and ahead.cell == robot:
                plan = TourPlan(ahead.route, []) if ahead.route is not None else (
                    self.planned(ahead))
            else:
                plan = self.follow(one_decision_late(self.previous, known, robot), robot)
            self.previous = known.copy()
        self.route = plan.route
        if not self.route:
            return 0
        move = action_towards(robot, self.route[0])
        if self.ties != 'plan' and plan.tied:
            tied = sorted({move} | {action_towards(robot, cell) for cell in plan.tied})
            settled = self.settle(known, robot, move, tied)
            if settled != move:
                # The rule's move, then a fresh plan from the cell it reaches.
                move = settled
                self.route = [neighbour(robot, move)]
        self.heading = move
        return move

    def settle(self, known: np.ndarray, robot: Cell, move: int, tied: List[int]) -> int:
        """Return the move among the tour's `tied` first moves that the tie rule takes.

        Either rule chooses among the tied moves onto unvisited neighbours only, and keeps the
        plan's `move` where none is left. Warnsdorff's rule keeps `move` if it is among those
        with the fewest onward cells, else takes the first of them. A learned rule takes the
        highest weighted sum of their TIE_FEATURES (`tour_first` 1 for the plan's own move),
        the first in `tied` on equal sums.
        """
        if self.weights is None:
            rule = fewest_onward_moves(known, robot, tied)
            return rule[0] if rule and move not in rule else move
        moves = [action for action in tied if is_unvisited_free(known, neighbour(robot, action))]
        if not moves or moves == [move]:
            return move
        scores = []
        for action in moves:
            values = tie_features(known, robot, action, self.heading, self.left_behind_too)
            values[TOUR_FIRST] = float(action == move)
            scores.append(float(values @ self.weights))
        return moves[int(np.argmax(scores))]

    def heading_for(self, cell: Cell, worker: Optional[Executor] = None) -> None:
        """Begin the next decision's route, from `cell`, on the map of the decision just made."""
        if not self.late or self.previous is None or worker is None:
            return
        seen = one_decision_late(self.previous, self.previous, cell)
        route = self.held(cell)
        if route and route_still_valid(seen, cell, route):
            self.ahead = Ahead(cell, seen, route, None)
        else:
            try:
                plan = worker.submit(plan_tour, seen, cell, self.horizon, self.trials, self.seed,
                                     self.ties != 'plan')
            except RuntimeError:  # a broken (BrokenProcessPool) or shut-down worker: act plans
                return
            self.ahead = Ahead(cell, seen, None, plan)

    def planned(self, ahead: Ahead) -> TourPlan:
        """Return the plan a worker made; if the worker failed, plan it here."""
        assert ahead.plan is not None
        try:
            return ahead.plan.result(timeout=PLAN_TIMEOUT)
        except Exception:  # a broken, stuck or shut-down worker: the same plan, made here
            return self.plan(ahead.seen, ahead.cell)

    def held(self, robot: Cell) -> List[Cell]:
        """Return the held route as seen from `robot` (its first cell dropped once reached)."""
        return self.route[1:] if self.route and self.route[0] == robot else list(self.route)

    def follow(self, known: np.ndarray, robot: Cell) -> TourPlan:
        """Return the held route while it is valid on `known`, else a fresh plan ([]: none)."""
        route = self.held(robot)
        return TourPlan(route, []) if route and route_still_valid(known, robot, route) else (
            self.plan(known, robot))

    def plan(self, known: np.ndarray, robot: Cell) -> TourPlan:
        """Return a fresh plan: the route (robot excluded) to the tour's first city; [] if none."""
        return plan_tour(known, robot, self.horizon, self.trials, self.seed, self.ties != 'plan')


def plan_tour(known: np.ndarray, robot: Cell, horizon: int, trials: int, seed: int,
              ties: bool = False) -> TourPlan:
    """Return a fresh plan: the route (robot excluded) to the first city of a tour; [] if none.

    With `ties`, also the first cells of the routes to its tied first cities
    (`tied_first_cities`).
    A plain function of its arguments, so that a worker process can make the plan.
    """
    rows, cols = known.shape
    traversable = (known == FREE) | (known == VISITED)
    parent: Dict[Cell, Optional[Cell]] = {robot: None}
    frontier = deque([robot])
    nearest: List[Cell] = []
    while frontier and len(nearest) < horizon:
        cell = frontier.popleft()
        for d_row, d_col in STEPS:
            onward = (cell[0] + d_row, cell[1] + d_col)
            if (0 <= onward[0] < rows and 0 <= onward[1] < cols and onward not in parent
                    and traversable[onward]):
                parent[onward] = cell
                frontier.append(onward)
                if known[onward] == FREE:
                    nearest.append(onward)
    if not nearest:
        return TourPlan([], [])

    def route_to(target: Cell) -> List[Cell]:
        route = [target]
        while parent[route[-1]] != robot:
            route.append(parent[route[-1]])  # type: ignore[arg-type]
        return route[::-1]
    if len(nearest) == 1:
        return TourPlan(route_to(nearest[0]), [])
    cities = [robot] + nearest
    distances = known_distances(traversable, cities)
    # Capped by trials, not by time, so the route is the same on any machine; the 1 s time limit
    # is only a guard.
    order = solve_open_path(distances, 0, 1.0, seed, trials)
    tied = tied_first_cities(distances, order) if ties else []
    return TourPlan(route_to(cities[order[1]]), [route_to(cities[city])[0] for city in tied])


def tied_first_cities(distances: np.ndarray, order: List[int]) -> List[int]:
    """Return the cities that begin an open path from `order[0]` no longer than `order`'s.

    Each is brought to the front of the path by one change of it: a 2-opt move (the path's
    stretch up to the city reversed) or an or-opt move (the city alone moved to the front). A
    local check, not a second solve: it costs one pass over the path.
    """
    d, o = distances, list(order)
    tied = []
    for p in range(2, len(o)):
        last = p + 1 == len(o)  # the city ends the path: no edge onwards to change
        two_opt = d[o[0], o[p]] - d[o[0], o[1]] + (
            0 if last else d[o[1], o[p + 1]] - d[o[p], o[p + 1]])
        or_opt = d[o[0], o[p]] + d[o[p], o[1]] - d[o[0], o[1]] - d[o[p - 1], o[p]] + (
            0 if last else d[o[p - 1], o[p + 1]] - d[o[p], o[p + 1]])
        if min(two_opt, or_opt) <= 0:
            tied.append(o[p])
    return tied


def known_tour_ties(seed: int = 0, **options) -> KnownTourPlanner:
    """Return known-tour with its tour's ties settled by Warnsdorff's rule (`known-tour-ties`)."""
    return KnownTourPlanner(seed=seed, ties='warnsdorff', **options)


def warnsdorff_tour_rule() -> np.ndarray:
    """Return the learned-rule weights that play known-tour-ties' moves exactly.

    Warnsdorff's degree outweighs everything (degrees are whole numbers, so a weight of -2
    against the plan's 0.5), the plan's own move next, then the order of `tied`. The search of
    a rule (ccpp-train-ties --planner known-tour-ties) starts here.
    """
    weights = np.zeros(len(TIE_FEATURES))
    weights[TIE_FEATURES.index('onward')], weights[TOUR_FIRST] = -2.0, 0.5
    return weights
