"""The `offline` reference: a near-optimal covering walk on the true map, the row to beat.

It is not a robot planner: it knows every cell before the first move. It solves the covering
walk as an open travelling-salesman path over the reachable cells, with shortest-path distances
on the 4-connected grid, from the start cell, with LKH-3 (Helsgaun's solver, through `elkai`)
under a time limit per map. Every benchmark table reports each planner's moves per cell and its
ratio to this walk on the same games.

The open path is solved by `ccpp_planner.game.tsp.solve_open_path`, which the `known-tour`
planner shares.
"""

from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.sparse.csgraph import shortest_path

from ccpp_planner.game.coverage_game import reachable_cells
from ccpp_planner.game.grid import Cell
from ccpp_planner.game.maps import Episode
from ccpp_planner.game.search import action_towards
from ccpp_planner.game.tsp import grid_graph, solve_open_path
from ccpp_planner.policies.base import Policy


def grid_distances(cells: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the shortest 4-connected path lengths (int32) between every pair of `cells`.

    Also returns scipy's predecessor matrix, from which `route` reads each shortest path.
    `cells` (N, 2) must be one connected free area. scipy's compiled breadth-first search
    (unweighted Dijkstra) over a sparse grid graph: a 64 x 64 garden takes about a second.
    """
    graph = grid_graph(cells)
    distances, predecessors = shortest_path(graph, method='D', unweighted=True,
                                            return_predecessors=True)
    if np.isinf(distances).any():
        raise ValueError('cells are not one connected area')
    return distances.astype(np.int32), predecessors


def route(predecessors: np.ndarray, source: int, target: int) -> List[int]:
    """Return the cities of a shortest path from `source` to `target`, the source excluded."""
    path = [target]
    while path[-1] != source:
        path.append(int(predecessors[source, path[-1]]))
    return path[-2::-1]


def covering_walk(obstacles: np.ndarray, start: Cell, seconds: float = 10.0) -> List[Cell]:
    """Return the cells of a near-shortest walk from `start` through every reachable cell.

    The walk lists each cell the robot passes, the start excluded; its length is the moves.
    """
    cells = np.argwhere(reachable_cells(np.asarray(obstacles, dtype=bool), start))
    first = int(np.flatnonzero((cells == np.asarray(start)).all(axis=1))[0])
    distances, predecessors = grid_distances(cells)
    order = solve_open_path(distances, first, seconds)
    walk: List[Cell] = []
    here, visited = first, {first}
    for city in order[1:]:
        if city in visited:
            continue  # passed on the way to an earlier city
        for step in route(predecessors, here, city):
            walk.append((int(cells[step, 0]), int(cells[step, 1])))
            visited.add(step)
        here = city
    return walk


class OfflineTour(Policy):
    """Plays the covering walk of the true map; `for_episode` gives it the map before a game."""

    name = 'offline'
    privileged = True

    def __init__(self, seed: int = 0, seconds: float = 10.0) -> None:
        self.seconds = seconds
        self.obstacles: Optional[np.ndarray] = None
        self.actions: Sequence[int] = ()
        self.next = 0

    def for_episode(self, episode: Episode) -> 'OfflineTour':
        """Return this policy holding `episode`'s true map (the benchmark calls it per game)."""
        self.obstacles = np.asarray(episode.obstacles, dtype=bool)
        return self

    def reset(self, known, robot, budget_left):
        if self.obstacles is None:
            raise RuntimeError('offline needs the true map: call for_episode(episode) first')
        walk = covering_walk(self.obstacles, robot, self.seconds)
        here, actions = robot, []
        for cell in walk:
            actions.append(action_towards(here, cell))
            here = cell
        self.actions, self.next = actions, 0

    def act(self, known, robot, budget_left):
        if self.next >= len(self.actions):
            return 0  # the walk is done; the game has ended on full coverage
        action = self.actions[self.next]
        self.next += 1
        return int(action)
