"""The grid every part of ccpp shares: cell states, moves and the one convention for the axes.

Axes (one convention for the game, the coverage map, the map loaders and the plots): a grid is
indexed ``[row, col]`` like an image. Row 0 is the far edge of the area in +y of the map frame
(north in an ENU odom frame, REP-103), and rows grow towards -y; columns grow with +x. So the move
``up`` (row - 1) drives the robot towards +y on the real map, ``right`` (col + 1) towards +x, and
a grid drawn with matplotlib's ``imshow`` (row 0 on top) looks like the area seen from above with
x to the right and y up. ROS ``OccupancyGrid`` messages store row 0 at the *lowest* y: convert with
:func:`to_occupancy_rows` and :func:`from_occupancy_rows`, never by hand.

Cell states follow the source thesis: 0 unknown, 1 free, 2 obstacle, 3 visited.
"""

from typing import Tuple

import numpy as np

UNKNOWN, FREE, OBSTACLE, VISITED = 0, 1, 2, 3
# Cells beyond the border, in the padded arrays only; the agent never sees this value.
OUTSIDE = 4
STATE_NAMES = ('unknown', 'free', 'obstacle', 'visited')

ACTIONS = ('up', 'down', 'left', 'right')
UP, DOWN, LEFT, RIGHT = range(4)
# (row, col) step of each action, in ACTIONS order.
ACTION_STEPS = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.int64)
# (x, y) direction of each action in the map frame, in ACTIONS order (see the axes above).
ACTION_DIRECTIONS = np.array([[0, 1], [0, -1], [-1, 0], [1, 0]], dtype=np.int64)

Cell = Tuple[int, int]


def neighbour(cell: Cell, action: int) -> Cell:
    """Return the cell one move away from `cell`."""
    d_row, d_col = ACTION_STEPS[action]
    return cell[0] + int(d_row), cell[1] + int(d_col)


def to_occupancy_rows(grid: np.ndarray) -> np.ndarray:
    """Return a [row, col] grid in OccupancyGrid row order (row 0 at the lowest y)."""
    return np.flipud(grid)


def from_occupancy_rows(grid: np.ndarray) -> np.ndarray:
    """Return an OccupancyGrid-ordered array (row 0 at the lowest y) as a [row, col] grid."""
    return np.flipud(grid)
