"""Shortest paths over the known map, shared by the classical planners and the safety layer."""

from collections import deque
from typing import List, Optional, Sequence

import numpy as np

from ccpp_planner.game.grid import ACTION_STEPS, Cell, FREE, OBSTACLE, UNKNOWN, VISITED

STEPS = tuple((int(d_row), int(d_col)) for d_row, d_col in ACTION_STEPS)
("Each action's (row, column) step as Python ints: the searches below run once or more a "
 "decision, and numpy's scalars, or a conversion on every call, cost them a third of their time.")


def action_towards(robot: Cell, cell: Cell) -> int:
    """Return the action that moves from `robot` to the 4-neighbour `cell`."""
    step = (cell[0] - robot[0], cell[1] - robot[1])
    for action, (d_row, d_col) in enumerate(STEPS):
        if (d_row, d_col) == step:
            return action
    raise ValueError(f'{cell} is not a 4-neighbour of {robot}')


def blocked_moves(known: np.ndarray, robot: Sequence[int]) -> np.ndarray:
    """Return, per action, whether it leads into a known obstacle or across the border."""
    rows, cols = known.shape
    blocked = np.zeros(4, dtype=bool)
    for action, (d_row, d_col) in enumerate(STEPS):
        row, col = robot[0] + d_row, robot[1] + d_col
        blocked[action] = not (0 <= row < rows and 0 <= col < cols) or known[row, col] == OBSTACLE
    return blocked


def is_open(known: np.ndarray, cell: Cell) -> bool:
    """Return whether `cell` is inside the map and known to be traversable (free or visited)."""
    row, col = cell
    return (0 <= row < known.shape[0] and 0 <= col < known.shape[1]
            and known[row, col] in (FREE, VISITED))


def route_still_valid(known: np.ndarray, robot: Cell, route: Sequence[Cell]) -> bool:
    """Return whether `route` starts next to `robot`, is open and still ends on an unvisited cell.

    A planner following a route replans when not: the robot was moved off it (a safety layer
    overrode a move) or the map changed under it (an obstacle appeared, the target was visited).
    """
    first = route[0]
    return (abs(first[0] - robot[0]) + abs(first[1] - robot[1]) == 1
            and all(is_open(known, cell) for cell in route) and known[route[-1]] == FREE)


def path_to_nearest_unvisited(known: np.ndarray, robot: Cell,
                              first_actions: Sequence[int] = range(4)) -> Optional[List[Cell]]:
    """Return the shortest path over known free cells to the nearest unvisited known free cell.

    The path starts after `robot` and ends on the target; None when no such cell is reachable.
    Neighbours are expanded in `first_actions` order, so callers choose how ties are broken
    (a planner passes its heading first to keep driving straight).

    Plain breadth-first search in Python: on grids of up to a few thousand cells it is faster
    than building a scipy.sparse.csgraph graph for every decision.
    """
    rows, cols = known.shape
    steps = [STEPS[a] for a in first_actions]
    parent = {robot: robot}
    frontier = deque([robot])
    while frontier:
        cell = frontier.popleft()
        for d_row, d_col in steps:
            row, col = cell[0] + d_row, cell[1] + d_col
            if not (0 <= row < rows and 0 <= col < cols) or (row, col) in parent:
                continue
            state = known[row, col]
            if state == OBSTACLE or state == UNKNOWN:
                continue
            parent[(row, col)] = cell
            if state == FREE:
                path = [(row, col)]
                while parent[path[-1]] != robot:
                    path.append(parent[path[-1]])
                return path[::-1]
            frontier.append((row, col))
    return None


def onward_degree(known: np.ndarray, cell: Cell, came_from: Cell) -> int:
    """Return how many neighbours of `cell`, other than `came_from`, may still need a visit.

    Counted: cells inside the map that are known free (unvisited) or unknown.
    """
    rows, cols = known.shape
    degree = 0
    for d_row, d_col in STEPS:
        row, col = cell[0] + d_row, cell[1] + d_col
        if (row, col) != came_from and 0 <= row < rows and 0 <= col < cols and (
                known[row, col] == FREE or known[row, col] == UNKNOWN):
            degree += 1
    return degree
