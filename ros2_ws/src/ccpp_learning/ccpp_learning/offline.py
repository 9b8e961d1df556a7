"""The `offline` reference: a near-optimal covering walk on the true map, the row to beat.

It is not a robot planner: it knows every cell before the first move. It solves the covering
walk as an open travelling-salesman path over the reachable cells, with shortest-path distances
on the 4-connected grid, from the start cell, with LKH-3 (Helsgaun's solver, through `elkai`)
under a time limit per map. Every benchmark table reports each planner's moves per cell and its
ratio to this walk on the same games.

The open path from a fixed start is the closed-tour solver's usual reduction: a dummy city at
distance 0 from every city, and a large constant on every edge between the start and another
real city. The best tour then runs start - dummy - ... , and cutting it at the dummy leaves a
path that begins at the start.
"""

import io
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from ccpp_planner.game.coverage_game import reachable_cells
from ccpp_planner.game.grid import Cell
from ccpp_planner.game.maps import Episode
from ccpp_planner.game.search import action_towards
from ccpp_planner.policies.base import Policy


def grid_distances(cells: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the shortest 4-connected path lengths (int32) between every pair of `cells`.

    Also returns scipy's predecessor matrix, from which `route` reads each shortest path.
    `cells` (N, 2) must be one connected free area. scipy's compiled breadth-first search
    (unweighted Dijkstra) over a sparse grid graph: a 64 x 64 garden takes about a second.
    """
    index = {(int(r), int(c)): i for i, (r, c) in enumerate(cells)}
    rows, cols = [], []
    for i, (r, c) in enumerate(cells.tolist()):
        for d_row, d_col in ((0, 1), (1, 0)):
            j = index.get((r + d_row, c + d_col))
            if j is not None:
                rows += [i, j]
                cols += [j, i]
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(cells), len(cells)))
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


def solve_open_path(distances: np.ndarray, start: int, seconds: float, seed: int = 1) -> List[int]:
    """Return an order of every city that begins at `start`, nearly minimising the path length.

    Calls LKH-3 through elkai's solver entry point with a TIME_LIMIT: elkai's public
    `DistanceMatrix.solve_tsp` passes only RUNS, and a 3,000-cell garden needs the time limit.
    """
    from elkai import _elkai  # the benchmark's dependency only, never the robot's
    n = len(distances)
    if n == 1:
        return [0]
    if n == 2:
        return [start, 1 - start]
    big = int(distances.max()) * (n + 1) + 1
    matrix = np.zeros((n + 1, n + 1), dtype=np.int64)
    matrix[:n, :n] = distances
    matrix[start, :n] += big
    matrix[:n, start] += big
    matrix[start, start] = 0
    np.fill_diagonal(matrix, 0)
    # LKH reads TSPLIB text, and elkai's build of it takes only a full matrix.
    text = io.StringIO()
    np.savetxt(text, matrix, fmt='%d')
    problem = (f'TYPE : TSP\nDIMENSION : {n + 1}\nEDGE_WEIGHT_TYPE : EXPLICIT\n'
               f'EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{text.getvalue()}EOF\n')
    params = (f'PROBLEM_FILE = :stdin:\nRUNS = 1\nSEED = {seed}\n'
              f'TIME_LIMIT = {seconds:.3f}\nMAX_TRIALS = {max(n, 100)}\n')
    tour = [city - 1 for city in _elkai.solve_problem(params, problem)]
    dummy = tour.index(n)
    tour = tour[dummy + 1:] + tour[:dummy]
    if tour[0] != start:
        tour.reverse()
    if tour[0] != start:
        raise RuntimeError('LKH returned a tour in which the start is not next to the dummy city')
    return tour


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
