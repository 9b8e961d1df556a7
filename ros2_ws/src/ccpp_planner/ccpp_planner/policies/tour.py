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
"""

from collections import deque
from typing import Dict, List, Optional

import numpy as np
from scipy.sparse.csgraph import shortest_path

from ccpp_planner.game.grid import ACTION_STEPS, Cell, FREE, VISITED
from ccpp_planner.game.search import action_towards, route_still_valid
from ccpp_planner.game.tsp import grid_graph, solve_open_path
from ccpp_planner.policies.base import Policy

STEPS = [tuple(step) for step in ACTION_STEPS.tolist()]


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


class KnownTourPlanner(Policy):
    """Drive to the first cell of an open tour through the `horizon` nearest unvisited cells."""

    def __init__(self, seed: int = 0, horizon: int = 160, trials: int = 5) -> None:
        if horizon < 1:
            raise ValueError(f'known-tour horizon must be at least 1 cell, not {horizon}')
        if trials < 1:
            raise ValueError(f'known-tour trials must be at least 1, not {trials}')
        try:
            import elkai  # noqa: F401  (LKH-3; checked here so a node fails at start, not mid-run)
        except ImportError as error:
            raise RuntimeError(f'known-tour needs the elkai package (pip install elkai): {error}')
        self.horizon, self.trials, self.seed = horizon, trials, seed + 1  # LKH's seed is >= 1
        self.route: List[Cell] = []

    def reset(self, known, robot, budget_left):
        self.route = []

    def moved(self, action):
        self.route = []

    def act(self, known, robot, budget_left):
        if self.route and self.route[0] == robot:
            self.route.pop(0)
        if not (self.route and route_still_valid(known, robot, self.route)):
            self.route = self.plan(known, robot)
            if not self.route:
                return 0  # nothing unvisited is in reach: the game is complete
        return action_towards(robot, self.route[0])

    def plan(self, known: np.ndarray, robot: Cell) -> List[Cell]:
        """Return the route (robot excluded) to the first city of a fresh tour; [] if none."""
        rows, cols = known.shape
        traversable = (known == FREE) | (known == VISITED)
        parent: Dict[Cell, Optional[Cell]] = {robot: None}
        frontier = deque([robot])
        nearest: List[Cell] = []
        while frontier and len(nearest) < self.horizon:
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
            return []
        target = nearest[0]
        if len(nearest) > 1:
            cities = [robot] + nearest
            # Capped by trials, not by time, so the route is the same on any machine; the 1 s
            # time limit is only a guard.
            order = solve_open_path(known_distances(traversable, cities), 0, 1.0, self.seed,
                                    self.trials)
            target = cities[order[1]]
        route = [target]
        while parent[route[-1]] != robot:
            route.append(parent[route[-1]])  # type: ignore[arg-type]
        return route[::-1]
