"""Open travelling-salesman paths with LKH-3 (Helsgaun's solver, through `elkai`).

Shared by the `known-tour` planner (a tour of the cells the robot knows, replanned as it
learns more) and the benchmark's `offline` reference (a tour of the true map). elkai is imported
when a path is first solved, so no other planner needs it.
"""

import io
from typing import List

import numpy as np
from scipy.sparse import csr_matrix


def grid_graph(cells: np.ndarray) -> csr_matrix:
    """Return the 4-connected graph of `cells` (N, 2), unit edges, nodes in the order given.

    The graph both tours' shortest paths run on (scipy.sparse.csgraph.shortest_path).
    """
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    shape = tuple(cells.max(axis=0) + 2) if len(cells) else (1, 1)
    index = np.full(shape, -1, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    sources, targets = [], []
    for step in ((0, 1), (1, 0)):
        onward = index[cells[:, 0] + step[0], cells[:, 1] + step[1]]  # the padding row is -1
        both = onward >= 0
        sources.append(np.flatnonzero(both))
        targets.append(onward[both])
    a, b = np.concatenate(sources), np.concatenate(targets)
    return csr_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))),
                      shape=(len(cells), len(cells)))


def solve_open_path(distances: np.ndarray, start: int, seconds: float, seed: int = 1,
                    trials: int = 0) -> List[int]:
    """Return an order of every city that begins at `start`, nearly minimising the path length.

    The open path from a fixed start is the closed-tour solver's usual reduction: a dummy city at
    distance 0 from every city, and a large constant on every edge between the start and another
    real city. The best tour then runs start - dummy - ... , and cutting it at the dummy leaves a
    path that begins at the start.

    Calls LKH-3 through elkai's solver entry point with a TIME_LIMIT: elkai's public
    `DistanceMatrix.solve_tsp` passes only RUNS, and a 3,000-cell garden needs the time limit.
    `trials` caps LKH's trials (default: the larger of the city count and 100). A path found
    within the trials, before the time limit, depends only on `seed`: the same on any machine.
    """
    from elkai import _elkai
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
              f'TIME_LIMIT = {seconds:.3f}\nMAX_TRIALS = {trials or max(n, 100)}\n')
    tour = [city - 1 for city in _elkai.solve_problem(params, problem)]
    dummy = tour.index(n)
    tour = tour[dummy + 1:] + tour[:dummy]
    if tour[0] != start:
        tour.reverse()
    if tour[0] != start:
        raise RuntimeError('LKH returned a tour in which the start is not next to the dummy city')
    return tour
