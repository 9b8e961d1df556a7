"""The planner's dynamic coverage map: robot-sized cells over a bounded area of the odom frame.

Cells hold the thesis' states (unknown / free / obstacle / visited). Perception grids are fused
with the robot's pose at their stamp: obstacle evidence marks a cell at once, and a marked cell is
cleared after `clear_after` free observations in a row, so that an obstacle that moved away does
not block the map for ever. The robot's cell becomes visited.

The axes are ccpp_planner.game.grid's, as in the game: row 0 is the +y edge of the area, so cell
(r, c) spans x in origin_x + [c, c + 1) * cell_size and y in origin_y + [rows - 1 - r,
rows - r) * cell_size; (origin_x, origin_y) is the map's lower-left corner in odom, as in an
OccupancyGrid. The game's `up` is +y here too.
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np

from ccpp_planner.game.grid import Cell, FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.game.search import path_to_nearest_unvisited


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in odom: metres and radians (REP-103)."""

    x: float
    y: float
    yaw: float


class CoverageMap:
    """Coverage states of a rows x cols area with square cells of `cell_size` metres."""

    def __init__(self, rows: int, cols: int, cell_size: float, origin_x: float, origin_y: float,
                 clear_after: int = 3, obstacle_fraction: float = 0.1,
                 free_fraction: float = 0.5) -> None:
        if rows <= 0 or cols <= 0 or cell_size <= 0:
            raise ValueError('coverage map needs rows, cols and cell_size > 0')
        self.rows, self.cols, self.cell_size = rows, cols, cell_size
        self.origin_x, self.origin_y = origin_x, origin_y
        self.clear_after = clear_after
        self.obstacle_fraction = obstacle_fraction
        self.free_fraction = free_fraction
        self.states = np.full((rows, cols), UNKNOWN, dtype=np.uint8)
        self.free_streak = np.zeros((rows, cols), dtype=np.int32)
        self.outside = np.zeros((rows, cols), dtype=bool)

    def cell_of(self, x: float, y: float) -> Optional[Cell]:
        """Return the cell holding odom point (x, y), or None outside the area."""
        col = math.floor((x - self.origin_x) / self.cell_size)
        row = self.rows - 1 - math.floor((y - self.origin_y) / self.cell_size)
        if 0 <= row < self.rows and 0 <= col < self.cols:
            return row, col
        return None

    def centre_of(self, cell: Cell) -> Tuple[float, float]:
        """Return the odom coordinates of a cell's centre."""
        return (self.origin_x + (cell[1] + 0.5) * self.cell_size,
                self.origin_y + (self.rows - cell[0] - 0.5) * self.cell_size)

    def centres(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return the odom (x, y) of every cell centre, two (rows, cols) arrays."""
        rows, cols = np.indices((self.rows, self.cols))
        return (self.origin_x + (cols + 0.5) * self.cell_size,
                self.origin_y + (self.rows - rows - 0.5) * self.cell_size)

    def bound_by(self, allowed: np.ndarray) -> None:
        """Mark cells outside a prior area (False in `allowed`) as obstacles for good."""
        self.outside = ~np.asarray(allowed, dtype=bool)
        self.states[self.outside] = OBSTACLE

    def allowed_by_prior(self, prior: np.ndarray, resolution: float,
                         origin: Tuple[float, float]) -> np.ndarray:
        """Return which cells have their centre on a free cell (0) of a prior map.

        `prior` is in OccupancyGrid row order (row 0 at the lowest y), unrotated, with its
        lower-left corner at `origin` in odom.
        """
        x, y = self.centres()
        i = np.floor((y - origin[1]) / resolution).astype(np.int64)
        j = np.floor((x - origin[0]) / resolution).astype(np.int64)
        height, width = prior.shape
        inside = (i >= 0) & (i < height) & (j >= 0) & (j < width)
        allowed = np.zeros((self.rows, self.cols), dtype=bool)
        allowed[inside] = prior[i[inside], j[inside]] == 0
        return allowed

    def clear(self, keep_obstacles: bool) -> None:
        """Forget every cell's state (the obstacles too, unless `keep_obstacles`)."""
        obstacles = self.states == OBSTACLE
        self.states[:] = UNKNOWN
        self.free_streak[:] = 0
        if keep_obstacles:
            self.states[obstacles] = OBSTACLE
        self.states[self.outside] = OBSTACLE

    def fuse_grid(self, grid: np.ndarray, resolution: float, grid_origin: Tuple[float, float],
                  pose: Pose2D) -> None:
        """Fuse a robot-centred occupancy grid (100 obstacle, 0 free, -1 unseen) in base_link.

        A coverage cell with obstacle evidence on at least `obstacle_fraction` of its observed
        grid cells (counting at least `free_fraction` of its area as observed) is an obstacle.
        A cell seen with no obstacle evidence becomes free if it was unknown; it counts one free
        observation when at least `free_fraction` of its area was seen, and `clear_after` of
        those in a row clear an obstacle. A thin strip seen at the edge of an obstacle cell (a
        camera cannot see right in front of it) never clears it.
        """
        rows, cols = np.nonzero(grid >= 0)
        if len(rows) == 0:
            return
        local_x = grid_origin[0] + (cols + 0.5) * resolution
        local_y = grid_origin[1] + (rows + 0.5) * resolution
        cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
        x = pose.x + cos_yaw * local_x - sin_yaw * local_y
        y = pose.y + sin_yaw * local_x + cos_yaw * local_y
        cell_cols = np.floor((x - self.origin_x) / self.cell_size).astype(np.int64)
        cell_rows = self.rows - 1 - np.floor((y - self.origin_y) / self.cell_size).astype(
            np.int64)
        inside = ((cell_rows >= 0) & (cell_rows < self.rows) & (cell_cols >= 0)
                  & (cell_cols < self.cols))
        flat = cell_rows[inside] * self.cols + cell_cols[inside]
        blocked = grid[rows[inside], cols[inside]] == 100
        size = self.rows * self.cols
        observed = np.bincount(flat, minlength=size).reshape(self.rows, self.cols)
        hits = np.bincount(flat, blocked, minlength=size).reshape(self.rows, self.cols)
        seen = observed > 0
        area = (self.cell_size / resolution) ** 2
        # Evidence is weighed against at least half a cell: one stray point in a sliver seen at
        # the edge of the view (depth noise smears an obstacle's face into the next cell) does
        # not block a whole cell; two do.
        weighed = np.maximum(observed, self.free_fraction * area)
        obstacle = seen & (hits > 0) & (hits >= self.obstacle_fraction * weighed)
        free = seen & (hits == 0)
        seen_free = free & (observed >= self.free_fraction * area)
        self.free_streak[obstacle | (free & ~seen_free)] = 0
        self.free_streak[seen_free] += 1
        states = self.states
        states[obstacle & (states != VISITED)] = OBSTACLE
        clear = seen_free & (states == OBSTACLE) & (self.free_streak >= self.clear_after)
        states[clear] = FREE
        states[free & (states == UNKNOWN)] = FREE
        states[self.outside] = OBSTACLE

    def mark_visited(self, cell: Cell) -> bool:
        """Mark the robot's cell as visited; return whether it was new."""
        first = self.states[cell] != VISITED
        self.states[cell] = VISITED
        self.free_streak[cell] = 0
        return bool(first)

    def counts(self, robot: Optional[Cell]) -> dict:
        """Return the covered, known free and reachable-known cell counts of CoverageStatus."""
        from scipy import ndimage
        open_cells = (self.states == FREE) | (self.states == VISITED)
        reachable = 0
        if robot is not None and open_cells[robot]:
            labels, _ = ndimage.label(open_cells)
            reachable = int((labels == labels[robot]).sum())
        return {'covered_cells': int((self.states == VISITED).sum()),
                'known_free_cells': int(open_cells.sum()),
                'reachable_known_cells': reachable}

    def is_complete(self, robot: Cell) -> bool:
        """Return whether no reachable known free cell is unvisited and no frontier is left."""
        return (path_to_nearest_unvisited(self.states, robot) is None
                and not self._frontier_reachable(robot))

    def _frontier_reachable(self, robot: Cell) -> bool:
        from scipy import ndimage
        open_cells = (self.states == FREE) | (self.states == VISITED)
        labels, _ = ndimage.label(open_cells)
        mine = labels == labels[robot]
        unknown = self.states == UNKNOWN
        near = np.zeros_like(mine)
        near[1:] |= mine[:-1]
        near[:-1] |= mine[1:]
        near[:, 1:] |= mine[:, :-1]
        near[:, :-1] |= mine[:, 1:]
        return bool((unknown & near).any())

    def to_state(self) -> dict:
        """Return what a restart needs, as arrays and numbers."""
        return {'states': self.states.copy(), 'free_streak': self.free_streak.copy(),
                'outside': self.outside.copy(),
                'geometry': np.array([self.rows, self.cols, self.cell_size, self.origin_x,
                                      self.origin_y])}

    def load_state(self, state: dict) -> None:
        """Restore a saved map; raise ValueError when its geometry differs from this map's."""
        geometry = np.asarray(state['geometry'], dtype=float)
        mine = np.array([self.rows, self.cols, self.cell_size, self.origin_x, self.origin_y])
        if geometry.shape != mine.shape or not np.allclose(geometry, mine):
            raise ValueError(f'saved map geometry {geometry.tolist()} != {mine.tolist()}')
        self.states = np.asarray(state['states'], dtype=np.uint8).copy()
        self.free_streak = np.asarray(state['free_streak'], dtype=np.int32).copy()
        self.outside = np.asarray(state['outside'], dtype=bool).copy()
