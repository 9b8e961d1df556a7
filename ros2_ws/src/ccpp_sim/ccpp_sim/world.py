"""The simulated world: obstacle cells with heights on flat ground, and a differential drive.

Plain numpy, no rclpy. The world frame is odom, its lower-left corner at (0, 0). The grid follows
ccpp_planner.game.grid's axes, like the planner's map: row 0 is the +y edge, so cell (row, col)
covers x in [col, col + 1) * cell_size and y in [rows - 1 - row, rows - row) * cell_size.
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import List, Tuple

import numpy as np


@dataclass
class RobotState:
    """Pose (m, rad) and velocity (m/s, rad/s) of the simulated robot in odom."""

    x: float
    y: float
    yaw: float
    linear: float = 0.0
    angular: float = 0.0


class SimWorld:
    """Obstacles on a grid; `boxes()` gives them as axis-aligned boxes for the ray caster."""

    def __init__(self, obstacles: np.ndarray, heights: np.ndarray, cell_size: float,
                 paving: np.ndarray = None) -> None:
        self.obstacles = np.asarray(obstacles, dtype=bool).copy()
        self.heights = np.asarray(heights, dtype=float).copy()
        self.cell_size = cell_size
        self.paving = (np.zeros_like(self.obstacles) if paving is None
                       else np.asarray(paving, dtype=bool).copy())
        'Ground cells that are not lawn (a path, a patio): driven over, grey to the camera.'
        self.dropped: List[Tuple[float, float, float, float]] = []

    @classmethod
    def garden(cls, seed: int, size: int, cell_size: float = 0.5) -> 'SimWorld':
        """Return a garden of ccpp_planner.game.maps.garden_map, with obstacle heights."""
        from ccpp_planner.game.maps import garden_map
        rng = np.random.default_rng(seed)
        obstacles = garden_map(rng, size)
        heights = np.where(obstacles, rng.choice([0.3, 0.8, 1.5], size=obstacles.shape), 0.0)
        # Flipped so that the garden lies in odom as every earlier run of the simulator had it.
        return cls(np.flipud(obstacles), np.flipud(heights), cell_size)

    @classmethod
    def from_file(cls, path: Path, cell_size: float) -> 'SimWorld':
        """Read a world: a map_server YAML (walls 1 m high) or a text grid ('#' obstacle).

        Text grids: '#' wall 1 m, 'T' tree 1.5 m, 'b' flower bed 0.3 m, 's' stone 0.2 m, 'p'
        paving (ground, not lawn), anything else lawn.
        """
        path = Path(path)
        if path.suffix in ('.yaml', '.yml'):
            from ccpp_planner.game.maps import load_map_server_map, resample_to_cells
            occupied, unknown = resample_to_cells(load_map_server_map(path), cell_size)
            obstacles = occupied | unknown  # image row 0 is the top: the +y edge, as the grid's
            return cls(obstacles, np.where(obstacles, 1.0, 0.0), cell_size)
        rows = [line.rstrip('\n') for line in path.read_text().splitlines()
                if line.strip() and not line.startswith(';')]
        width = max(len(r) for r in rows)
        glyphs = np.array([list(r.ljust(width, '.')) for r in rows])  # the top line is +y
        heights = {'#': 1.0, 'T': 1.5, 'b': 0.3, 's': 0.2}
        height = np.vectorize(lambda g: heights.get(g, 0.0))(glyphs)
        return cls(height > 0, height, cell_size, glyphs == 'p')

    def cell_of(self, x: float, y: float) -> Tuple[int, int]:
        """Return the (row, col) of odom point (x, y); outside the world too."""
        rows = self.obstacles.shape[0]
        return rows - 1 - math.floor(y / self.cell_size), math.floor(x / self.cell_size)

    def centre_of(self, cell: Tuple[int, int]) -> Tuple[float, float]:
        """Return the odom (x, y) of a cell's centre."""
        rows = self.obstacles.shape[0]
        return (cell[1] + 0.5) * self.cell_size, (rows - cell[0] - 0.5) * self.cell_size

    def is_blocked(self, x: float, y: float) -> bool:
        """Return whether (x, y) lies in an obstacle cell or outside the world."""
        row, col = self.cell_of(x, y)
        rows, cols = self.obstacles.shape
        return not (0 <= row < rows and 0 <= col < cols) or bool(self.obstacles[row, col])

    def drop_obstacle(self, x: float, y: float, size: float, height: float) -> List[Tuple]:
        """Add a square obstacle; return the cells it covers."""
        half = size / 2
        cells = []
        rows = self.obstacles.shape[0]
        for y_index in range(*self._span(y - half, y + half)):
            row = rows - 1 - y_index
            for col in range(*self._span(x - half, x + half)):
                if 0 <= row < self.obstacles.shape[0] and 0 <= col < self.obstacles.shape[1]:
                    self.obstacles[row, col] = True
                    self.heights[row, col] = max(self.heights[row, col], height)
                    cells.append((row, col))
        self.dropped.append((x, y, size, height))
        return cells

    def _span(self, low: float, high: float) -> Tuple[int, int]:
        return math.floor(low / self.cell_size), math.floor(high / self.cell_size - 1e-9) + 1

    def paving_patches(self) -> List[Tuple[float, float, float, float]]:
        """Return the paving cells as (x0, x1, y0, y1) rectangles in odom, one per cell."""
        c, rows = self.cell_size, self.obstacles.shape[0]
        return [(col * c, (col + 1) * c, (rows - 1 - row) * c, (rows - row) * c)
                for row, col in zip(*np.nonzero(self.paving))]

    def boxes(self, inset: float = 0.08) -> List[Tuple[float, float, float, float, float]]:
        """Return the obstacles as (x0, x1, y0, y1, height) boxes, runs of a row merged.

        Boxes are `inset` inside their cells, so that a face never lies on a cell boundary
        (where a perception grid cell could fall on either side of it); the world's border gets
        low walls 0.3 m outside the area so that the camera sees where the lawn ends.
        """
        boxes = []
        c = self.cell_size
        rows, cols = self.obstacles.shape
        for row in range(rows):
            col = 0
            while col < cols:
                if not self.obstacles[row, col]:
                    col += 1
                    continue
                start, height = col, self.heights[row, col]
                while col < cols and self.obstacles[row, col] and self.heights[row, col] == height:
                    col += 1
                boxes.append((start * c + inset, col * c - inset, (rows - 1 - row) * c + inset,
                              (rows - row) * c - inset, float(height)))
        width, depth, gap, wall = cols * c, rows * c, 0.3, 0.2
        boxes += [(-gap - wall, -gap, -gap - wall, depth + gap + wall, 0.5),
                  (width + gap, width + gap + wall, -gap - wall, depth + gap + wall, 0.5),
                  (-gap, width + gap, -gap - wall, -gap, 0.5),
                  (-gap, width + gap, depth + gap, depth + gap + wall, 0.5)]
        return boxes


def step_diff_drive(state: RobotState, linear: float, angular: float, dt: float,
                    world: SimWorld, rng: np.random.Generator, noise: float = 0.0) -> bool:
    """Integrate one step of a differential drive; return False when an obstacle stopped it."""
    yaw = state.yaw + angular * dt
    x = state.x + linear * math.cos(yaw) * dt
    y = state.y + linear * math.sin(yaw) * dt
    if noise > 0:
        x += rng.normal(0, noise * abs(linear) * dt)
        y += rng.normal(0, noise * abs(linear) * dt)
        yaw += rng.normal(0, noise * abs(angular) * dt)
    state.yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    state.angular = angular
    if world.is_blocked(x, y) and world.cell_of(x, y) != world.cell_of(state.x, state.y):
        state.linear = 0.0  # the robot's centre may not enter an obstacle cell
        return False
    state.x, state.y, state.linear = x, y, linear
    return True
