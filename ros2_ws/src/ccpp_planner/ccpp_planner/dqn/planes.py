"""The multi-scale planes of the ccpp observation (v3 and v4), compiled with numba.

Deliberately a compiled loop, not numpy: a robot decides once a move, on a core that has slept,
and there the planes' forty-odd small numpy calls cost four times their warm time. Measured on
a 64 x 64 map, one core, 300 builds each after a 30 ms wait: numpy 0.561 ms median and 0.736 ms
p99, this loop 0.121 and 0.171 ms (docs/benchmark.md, "The planes as one compiled loop").
The planes are the numpy version's to the byte (400 random maps of 3-69 cells a side).

The function is cached on disk (``cache=True``): a process compiles it once, later processes
load it.
"""

from numba import njit
import numpy as np

from ccpp_planner.game.grid import FREE, OBSTACLE, UNKNOWN, VISITED


@njit(cache=True, nogil=True)
def block_planes(known, row, col, radius, scales, values, value_rows, planes):  # pragma: no cover
    """Write the planes of `known` (uint8 cell states) seen from (`row`, `col`) to `planes`.

    Plane 5 s + c is channel c (obstacle or outside, free unvisited, visited, unknown, frontier)
    at scale `scales[s]`. Block (i, j) of scale b covers the b x b cells whose first row is
    row + (i - radius) b - b // 2 (columns alike); its value is `values[value_rows[s] + n]`,
    n the count of its cells in the channel, cells outside the map counted as obstacles.
    """
    rows, cols = known.shape
    # Integral images of the five channels over the whole map: a block's count is four reads.
    integral = np.zeros((5, rows + 1, cols + 1), np.int32)
    for r in range(rows):
        for c in range(cols):
            state = known[r, c]
            frontier = 0
            if state == FREE or state == VISITED:
                if ((r > 0 and known[r - 1, c] == UNKNOWN)
                        or (r + 1 < rows and known[r + 1, c] == UNKNOWN)
                        or (c > 0 and known[r, c - 1] == UNKNOWN)
                        or (c + 1 < cols and known[r, c + 1] == UNKNOWN)):
                    frontier = 1
            cell = (state == OBSTACLE, state == FREE, state == VISITED, state == UNKNOWN,
                    frontier == 1)
            for channel in range(5):
                integral[channel, r + 1, c + 1] = (
                    cell[channel] + integral[channel, r, c + 1] + integral[channel, r + 1, c]
                    - integral[channel, r, c])
    side = 2 * radius + 1
    for s in range(scales.shape[0]):
        b = scales[s]
        for i in range(side):
            top = row + (i - radius) * b - b // 2
            bottom = min(max(top + b, 0), rows)
            top = min(max(top, 0), rows)
            for j in range(side):
                left = col + (j - radius) * b - b // 2
                right = min(max(left + b, 0), cols)
                left = min(max(left, 0), cols)
                outside = b * b - (bottom - top) * (right - left)
                for channel in range(5):
                    count = (integral[channel, bottom, right] - integral[channel, top, right]
                             - integral[channel, bottom, left] + integral[channel, top, left])
                    if channel == 0:
                        count += outside
                    planes[5 * s + channel, i, j] = values[value_rows[s] + count]


def warm_up() -> None:
    """Compile (or load from numba's cache) `block_planes` now rather than at the first move."""
    block_planes(np.zeros((3, 3), np.uint8), 1, 1, 1, np.array([1, 3]),
                 np.zeros(20, np.uint8), np.array([0, 10]), np.zeros((10, 3, 3), np.uint8))
