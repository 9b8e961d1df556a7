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
from typing import Optional, Sequence, Tuple

import numpy as np

from ccpp_planner.game.grid import Cell, FREE, OBSTACLE, UNKNOWN, VISITED


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in odom: metres and radians (REP-103)."""

    x: float
    y: float
    yaw: float


def crop_grid(grid: np.ndarray, resolution: float, origin: Tuple[float, float],
              radius: float) -> Tuple[np.ndarray, Tuple[float, float]]:
    """Return the part of a robot-centred grid within `radius` of base_link, and its origin.

    A view, no copy: whatever the grid's size, the per-cell work after it is bounded.
    """
    height, width = grid.shape
    first_col = max(0, math.ceil((-radius - origin[0]) / resolution - 0.5))
    last_col = min(width - 1, math.floor((radius - origin[0]) / resolution - 0.5))
    first_row = max(0, math.ceil((-radius - origin[1]) / resolution - 0.5))
    last_row = min(height - 1, math.floor((radius - origin[1]) / resolution - 0.5))
    if last_col < first_col or last_row < first_row:
        return grid[:0, :0], origin
    return (grid[first_row:last_row + 1, first_col:last_col + 1],
            (origin[0] + first_col * resolution, origin[1] + first_row * resolution))


class CoverageMap:
    """Coverage states of a rows x cols area with square cells of `cell_size` metres."""

    def __init__(self, rows: int, cols: int, cell_size: float, origin_x: float, origin_y: float,
                 clear_after: int = 3, obstacle_fraction: float = 0.1,
                 free_fraction: float = 0.5, mark_after: int = 2,
                 obstacle_range: float = 2.0, lawn_only: bool = False) -> None:
        if rows <= 0 or cols <= 0 or cell_size <= 0:
            raise ValueError('coverage map needs rows, cols and cell_size > 0')
        self.rows, self.cols, self.cell_size = rows, cols, cell_size
        self.origin_x, self.origin_y = origin_x, origin_y
        self.clear_after = clear_after
        self.mark_after = mark_after
        self.obstacle_range = obstacle_range
        self.obstacle_fraction = obstacle_fraction
        self.free_fraction = free_fraction
        self.lawn_only = lawn_only
        'Only ground seen as lawn (fuse_lawn) is entered: see unseen().'
        self.states = np.full((rows, cols), UNKNOWN, dtype=np.uint8)
        self.free_streak = np.zeros((rows, cols), dtype=np.int32)
        self.hit_streak = np.zeros((rows, cols), dtype=np.int32)
        self.outside = np.zeros((rows, cols), dtype=bool)
        'Cells that are obstacles for good: off the prior map or in a keep-out zone.'
        self.prior_outside = np.zeros((rows, cols), dtype=bool)
        self.keepout = np.zeros((rows, cols), dtype=bool)
        self.not_lawn = np.zeros((rows, cols), dtype=bool)
        'Cells seen as ground that is not lawn (fuse_lawn): outside the area while it lasts.'
        self.lawn_streak = np.zeros((rows, cols), dtype=np.int32)
        'Views in a row: > 0 mostly not lawn, < 0 mostly lawn.'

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
        self.prior_outside = ~np.asarray(allowed, dtype=bool)
        self._update_outside()

    def set_keepout(self, forbidden: np.ndarray) -> None:
        """Forbid the cells True in `forbidden` (keep-out zones): obstacles while they last.

        They are never entered and never count as uncovered. Cells a new mask no longer forbids
        become unknown again, for perception to see.
        """
        self.keepout = np.asarray(forbidden, dtype=bool).copy()
        self._update_outside()

    def _update_outside(self) -> None:
        outside = self.prior_outside | self.keepout | self.not_lawn
        released = self.outside & ~outside & (self.states == OBSTACLE)
        self.states[released] = UNKNOWN
        self.outside = outside
        self.states[outside] = OBSTACLE

    def _sample_offsets(self) -> np.ndarray:
        """Return 3 x 3 points of a unit square: corners (pulled in a hair), edges, centre."""
        ticks = np.array([1e-6, 0.5, 1.0 - 1e-6])
        return np.stack(np.meshgrid(ticks, ticks), -1).reshape(-1, 2)

    def touched_by(self, marked: np.ndarray, resolution: float, origin: Tuple[float, float],
                   yaw: float = 0.0) -> Tuple[np.ndarray, np.ndarray]:
        """Return (touched, covered) cells: touched by a True cell of `marked`, wholly on the grid.

        A cell is touched when any part of a True cell of `marked` overlaps it. `marked` is a
        grid in OccupancyGrid row order (row 0 along its lowest y), with its corner cell's
        corner at `origin` in the map frame and rotated by `yaw`. The any-part rule
        is checked both ways, at 3 x 3 points a cell: points of each marked cell land in the
        cells they touch (exact when the grid is the finer), and points of each coverage cell
        look up the grid cells under them (exact when the coverage cells are the finer).
        """
        marked = np.asarray(marked, dtype=bool)
        height, width = marked.shape
        cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
        offsets = self._sample_offsets()
        touched = np.zeros((self.rows, self.cols), dtype=bool)
        # Grid cells -> coverage cells.
        i, j = np.nonzero(marked)
        if len(i):
            u = (j[:, None] + offsets[None, :, 0]) * resolution
            v = (i[:, None] + offsets[None, :, 1]) * resolution
            x = origin[0] + cos_yaw * u - sin_yaw * v
            y = origin[1] + sin_yaw * u + cos_yaw * v
            cols = np.floor((x - self.origin_x) / self.cell_size).astype(np.int64)
            rows = self.rows - 1 - np.floor((y - self.origin_y) / self.cell_size).astype(np.int64)
            inside = (rows >= 0) & (rows < self.rows) & (cols >= 0) & (cols < self.cols)
            touched[rows[inside], cols[inside]] = True
        # Coverage cells -> grid cells.
        cell_rows, cell_cols = np.indices((self.rows, self.cols))
        x = self.origin_x + (cell_cols[..., None] + offsets[:, 0]) * self.cell_size
        y = self.origin_y + (self.rows - 1 - cell_rows[..., None] + offsets[:, 1]) * self.cell_size
        dx, dy = x - origin[0], y - origin[1]
        gj = np.floor((cos_yaw * dx + sin_yaw * dy) / resolution).astype(np.int64)
        gi = np.floor((-sin_yaw * dx + cos_yaw * dy) / resolution).astype(np.int64)
        on_grid = (gi >= 0) & (gi < height) & (gj >= 0) & (gj < width)
        hit = np.zeros(on_grid.shape, dtype=bool)
        hit[on_grid] = marked[gi[on_grid], gj[on_grid]]
        touched |= hit.any(axis=-1)
        return touched, on_grid.all(axis=-1)

    def allowed_by_prior(self, prior: np.ndarray, resolution: float,
                         origin: Tuple[float, float], yaw: float = 0.0) -> np.ndarray:
        """Return which cells lie wholly on free cells (0) of a prior map (the any-part rule).

        A cell any part of which is on an occupied or unknown prior cell, or off the prior map,
        is outside the area, as the map loader resamples map_server maps
        (ccpp_planner.game.maps.resample_to_cells).
        """
        touched, covered = self.touched_by(np.asarray(prior) != 0, resolution, origin, yaw)
        return covered & ~touched

    def forbidden_by_mask(self, mask: np.ndarray, resolution: float,
                          origin: Tuple[float, float], yaw: float = 0.0) -> np.ndarray:
        """Return which cells any part of a keep-out cell (> 0, nav2's keepout mask) overlaps."""
        return self.touched_by(np.asarray(mask) > 0, resolution, origin, yaw)[0]

    def forbidden_by_polygons(self, polygons: Sequence[Sequence[Sequence[float]]]) -> np.ndarray:
        """Return which cells any part of a keep-out polygon ([[x, y], ...] in metres) overlaps.

        Each polygon is drawn on a grid four times finer than the cells (the map loader's
        even-odd rule at the fine cells' centres), its vertices included, and that grid decides
        by the any-part rule.
        """
        from ccpp_planner.game.maps import inside_polygon
        forbidden = np.zeros((self.rows, self.cols), dtype=bool)
        fine = self.cell_size / 4.0
        for polygon in polygons:
            vertices = np.asarray(polygon, dtype=float)
            if vertices.ndim != 2 or vertices.shape[1] != 2 or len(vertices) < 3:
                raise ValueError(f'a keep-out polygon needs 3 or more [x, y] points, got '
                                 f'{np.asarray(polygon).tolist()}')
            low = vertices.min(axis=0) - fine
            high = vertices.max(axis=0) + fine
            width, height = np.ceil((high - low) / fine).astype(int)
            # Fine-grid (row, col) coordinates: rows along y, as an OccupancyGrid's.
            inside = inside_polygon(((vertices - low) / fine)[:, ::-1], height, width)
            for vx, vy in vertices:  # a sliver thinner than the fine grid still counts
                inside[min(int((vy - low[1]) / fine), height - 1),
                       min(int((vx - low[0]) / fine), width - 1)] = True
            forbidden |= self.touched_by(inside, fine, (low[0], low[1]))[0]
        return forbidden

    def clear(self, keep_obstacles: bool) -> None:
        """Forget every cell's state (obstacles and not-lawn too, unless `keep_obstacles`)."""
        obstacles = self.states == OBSTACLE
        self.states[:] = UNKNOWN
        self.free_streak[:] = 0
        self.hit_streak[:] = 0
        if keep_obstacles:
            self.states[obstacles] = OBSTACLE
        else:
            self.not_lawn[:] = False
            self.lawn_streak[:] = 0
            self.outside = self.prior_outside | self.keepout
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

        Obstacle evidence counts within `obstacle_range` of the robot only, and marks a cell after
        `mark_after` views in a row. Farther away, stereo depth noise (it grows with the square
        of the range) smears an obstacle's face into the next cell in view after view; a cell
        with obstacle points beyond the range is left as it is, neither free nor an obstacle.
        Nearer, a stray point or two (a flying pixel, a ground plane fitted slightly tilted) is
        in one view only.
        """
        projected = self._project(grid, resolution, grid_origin, pose)
        if projected is None:
            return
        flat, values, local_x, local_y = projected
        blocked = values == 100
        near = np.hypot(local_x, local_y) <= self.obstacle_range
        size = self.rows * self.cols
        observed = np.bincount(flat, minlength=size).reshape(self.rows, self.cols)
        hits = np.bincount(flat, blocked & near, minlength=size).reshape(self.rows, self.cols)
        far_hits = np.bincount(flat, blocked & ~near, minlength=size).reshape(self.rows,
                                                                              self.cols)
        seen = observed > 0
        area = (self.cell_size / resolution) ** 2
        # Evidence is weighed against at least half a cell: one stray point in a sliver seen at
        # the edge of the view (depth noise smears an obstacle's face into the next cell) does
        # not block a whole cell; two do.
        weighed = np.maximum(observed, self.free_fraction * area)
        obstacle = seen & (hits > 0) & (hits >= self.obstacle_fraction * weighed)
        free = seen & (hits == 0) & (far_hits == 0)
        seen_free = free & (observed >= self.free_fraction * area)
        # Evidence against a cell ends its run of free views; a streak below zero (a cell blocked
        # on the robot's own evidence, mark_blocked) keeps what it still owes.
        reset = obstacle | (free & ~seen_free)
        self.free_streak[reset] = np.minimum(self.free_streak[reset], 0)
        self.free_streak[seen_free] += 1
        self.hit_streak[free] = 0
        self.hit_streak[obstacle] += 1
        states = self.states
        # A stray point or two (a flying pixel, a ground plane fitted a little tilted) is in one
        # view only; a real obstacle is in every view of it: `mark_after` views in a row mark it.
        marked = obstacle & (self.hit_streak >= self.mark_after)
        states[marked & (states != VISITED)] = OBSTACLE
        clear = seen_free & (states == OBSTACLE) & (self.free_streak >= self.clear_after)
        states[clear] = FREE
        states[free & (states == UNKNOWN)] = FREE
        states[self.outside] = OBSTACLE

    def _project(self, grid: np.ndarray, resolution: float, grid_origin: Tuple[float, float],
                 pose: Pose2D):
        """Return the coverage cell (flat index), value and base_link x, y of every seen cell.

        Of a robot-centred grid (-1 unseen) placed at `pose`; None when nothing is seen.
        """
        rows, cols = np.nonzero(grid >= 0)
        if len(rows) == 0:
            return None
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
        return flat, grid[rows[inside], cols[inside]], local_x[inside], local_y[inside]

    def unseen(self, cell: Cell) -> bool:
        """Return whether a cell must be seen before the robot drives into it.

        Unknown cells; with lawn_only, also a cell not seen as lawn in its last view (lawn is
        known only from colour, and a free cell may be paving).
        """
        state = self.states[cell]
        return bool(state == UNKNOWN or (self.lawn_only and state != VISITED
                                         and self.lawn_streak[cell] >= 0))

    def fuse_lawn(self, grid: np.ndarray, resolution: float, grid_origin: Tuple[float, float],
                  pose: Pose2D) -> None:
        """Fuse a robot-centred lawn grid (0 lawn, 100 not lawn, -1 no ground seen) in base_link.

        A coverage cell a quarter of whose area was seen as ground counts one view (the camera
        sees no ground right in front of the robot, so the cell ahead is never seen whole): not
        lawn when most of that ground is not lawn, lawn otherwise. After `mark_after`
        views in a row of not lawn the cell is outside the area, as a keep-out cell is: never
        entered, never owed. `clear_after` views in a row of lawn bring it back (unknown, for
        perception to see). A visited cell stays visited: the robot has covered it.
        """
        projected = self._project(grid, resolution, grid_origin, pose)
        if projected is None:
            return
        flat, values, _, _ = projected
        size = self.rows * self.cols
        observed = np.bincount(flat, minlength=size).reshape(self.rows, self.cols)
        other = np.bincount(flat, values == 100, minlength=size).reshape(self.rows, self.cols)
        viewed = observed >= 0.25 * (self.cell_size / resolution) ** 2
        not_lawn = viewed & (2 * other > observed)
        lawn = viewed & ~not_lawn
        streak = self.lawn_streak
        streak[not_lawn] = np.maximum(streak[not_lawn], 0) + 1
        streak[lawn] = np.minimum(streak[lawn], 0) - 1
        marked = (streak >= self.mark_after) & (self.states != VISITED)
        cleared = streak <= -self.clear_after
        changed = (marked & ~self.not_lawn) | (cleared & self.not_lawn)
        if changed.any():
            self.not_lawn = (self.not_lawn | marked) & ~cleared
            self._update_outside()

    def mark_visited(self, cell: Cell) -> bool:
        """Mark the robot's cell as visited; return whether it was new."""
        first = self.states[cell] != VISITED
        self.states[cell] = VISITED
        self.free_streak[cell] = 0
        return bool(first)

    def reachable(self, robot: Optional[Cell]) -> np.ndarray:
        """Return the known free (or visited) cells connected to the robot's cell through them."""
        from scipy import ndimage
        open_cells = (self.states == FREE) | (self.states == VISITED)
        if robot is None or not open_cells[robot]:
            return np.zeros_like(open_cells)
        labels, _ = ndimage.label(open_cells)
        return labels == labels[robot]

    def frontier(self, reachable: np.ndarray) -> np.ndarray:
        """Return the unknown cells next to a `reachable` cell: what is still to be seen."""
        mine = reachable
        near = np.zeros_like(mine)
        near[1:] |= mine[:-1]
        near[:-1] |= mine[1:]
        near[:, 1:] |= mine[:, :-1]
        near[:, :-1] |= mine[:, 1:]
        return near & (self.states == UNKNOWN)

    def counts(self, robot: Optional[Cell]) -> dict:
        """Return the cell counts of CoverageStatus and whether the area is covered.

        covered and known free count the whole map; `covered_reachable` only the cells
        connected to the robot, which the coverage ratio and `complete` speak of.
        """
        reachable = self.reachable(robot)
        frontier = self.frontier(reachable)
        return {'covered_cells': int((self.states == VISITED).sum()),
                'known_free_cells': int(((self.states == FREE) | (self.states == VISITED)).sum()),
                'reachable_known_cells': int(reachable.sum()),
                'frontier_cells': int(frontier.sum()),
                'covered_reachable': int((reachable & (self.states == VISITED)).sum()),
                'complete': bool(reachable.any() and not (reachable & (self.states == FREE)).any()
                                 and not frontier.any())}

    def is_complete(self, robot: Cell) -> bool:
        """Return whether no reachable known free cell is unvisited and no frontier is left."""
        return self.counts(robot)['complete']

    def mark_blocked(self, cell: Cell, free_views_to_clear: int) -> None:
        """Take `cell` as an obstacle on the robot's own evidence (a stall, a timeout).

        It is cleared like any obstacle, by free observations in a row, but only after
        `free_views_to_clear` of them: the evidence was the robot's, not the camera's.
        """
        self.states[cell] = OBSTACLE
        self.free_streak[cell] = self.clear_after - free_views_to_clear

    def to_state(self) -> dict:
        """Return what a restart needs, as arrays and numbers."""
        return {'states': self.states.copy(), 'free_streak': self.free_streak.copy(),
                'outside': self.outside.copy(), 'keepout': self.keepout.copy(),
                'not_lawn': self.not_lawn.copy(),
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
        self.keepout = np.asarray(state.get('keepout', np.zeros_like(self.outside)),
                                  dtype=bool).copy()
        self.not_lawn = np.asarray(state.get('not_lawn', np.zeros_like(self.outside)),
                                   dtype=bool).copy()
        self.prior_outside = self.outside & ~self.keepout & ~self.not_lawn
