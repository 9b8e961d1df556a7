"""Whether the known map is a building floor: the rule that hands a game to the floor player.

The ccpp set plays the v3 network on lawns, where it is the best planner here, and hands a game
to its floor player (known-tour-ties in the shipped set, or the opt-in v4 network, the tour's
move as a feature) once the robot has seen that it drives a building floor, where v3 needs
7-12 % more moves than a tour of the known map (docs/benchmark.md, "The floor rule"). Three
signs, any of which is enough; the first two read the known map, the third the game's own play:

* **a door**: a gap of one to three traversable cells in a straight, one-cell-thin wall, with at
  least two wall cells on each side. A cell of a thin wall is a known obstacle with known
  traversable cells on both sides across the wall.
* **a cluttered floor**: at least `CLUTTER_CELLS` known traversable cells, of which at least
  `CLUTTER_SHARE` have a known obstacle as a 4-neighbour; or, early in a game, at least
  `EARLY_CLUTTER_CELLS` of which at least `EARLY_CLUTTER_SHARE` do. The area's border does not
  count: it is where the user drew the area, not something the robot saw, and on small lawns it
  alone would make most cells edge cells.
* **a game that pays**: at least `PAID_MOVES` of the moves made so far found no new cell (a
  move onto a visited cell, or a bump), and they are at least `PAID_SHARE` of the moves. It is
  what a floor costs v3, seen whatever the map looks like: on the real basement map the
  clutter sign came after 125 to 640 moves on 7 of 20 starts, where v3 had been paying
  for a while (docs/benchmark.md, "The revisit sign").

The thresholds were chosen on the tuning seeds' known maps, sampled every 10 moves of the v3
network's games (80 lawns: gardens 24, 32 and 64, fields 32 and 48; 45 floors: rooms 32 and 40,
indoor floors 40 and 48), as the middle of the thresholds under which no lawn map met either
sign at any time (share 0.35-0.5 at 200 cells). Every floor met one, on average after 17 % of its
game on the indoor floors and 9 % on the rooms.

The early sign came later (2026-12-24): on the indoor floors the moves v3 makes before the
hand-over cost what the set loses to known-tour there (docs/benchmark.md, "An earlier floor
sign"). It was chosen on the known map after every move of v3's games on 110 tuning lawns
(gardens 24, 32 and 64, fields 32 and 48, seeds 21 to 23): at 60 known cells no lawn ever had
45 % or more of them beside an obstacle (40 % was met twice, 50 % at 50 cells never, 50 % at
40 cells once), so 60 cells and 50 %, one step above the last clean share. It only matters below
200 cells: above, the first clutter sign is the weaker one.

The revisit sign came last (2026-12-25), its thresholds chosen on the tuning lawns alone: v3's
moves on 90 lawns of seeds 21 to 23 (gardens 24, 32 and 64, fields 32 and 48), the known map
every 5 moves. 20 moves and a tenth is the smallest count at that share that no tuning lawn
met at any time (15 was met once); 90 lawns of seeds 24 and 25 and the 350 held-out lawns of
seeds 11 and 12 never met it either, nor did nav2's depot map, where v3 alone (1.0409 moves
per cell on 20 starts) needs fewer moves than the set with its floor player (1.0498).

Hand-written with numba, not scipy's morphology: it runs at every decision until it holds, and
one pass over a 64 x 64 map takes about 25 microseconds.
"""

from typing import Tuple

import numba
import numpy as np

from ccpp_planner.game.grid import FREE, OBSTACLE, VISITED

DOOR_WIDTHS = (1, 3)
'Narrowest and widest door, in cells.'
DOOR_JAMB = 2
'Wall cells a door needs on each side.'
CLUTTER_CELLS = 200
'Known traversable cells before the clutter sign counts.'
CLUTTER_SHARE = 0.45
'Share of the known traversable cells beside a known obstacle that makes a floor.'
EARLY_CLUTTER_CELLS = 60
'Known traversable cells before the early clutter sign counts.'
EARLY_CLUTTER_SHARE = 0.5
'Share of them beside a known obstacle that makes a floor early in a game.'
PAID_MOVES = 20
'Moves without a new cell before the revisit sign counts.'
PAID_SHARE = 0.1
"Share of a game's moves without a new cell that makes a floor."


@numba.njit(cache=True)
def _doors_along_rows(known: np.ndarray, widest: int, jamb: int) -> int:
    """Count the doors in the one-cell-thin walls that run along the rows of `known`."""
    rows, cols = known.shape
    doors = 0
    for r in range(rows):
        run_end = -1  # last cell of the latest thin-wall run
        run_length = 0
        previous_length = 0
        previous_end = -2
        for c in range(cols + 1):
            thin = False
            if c < cols and known[r, c] == OBSTACLE and 0 < r < rows - 1:
                above, below = known[r - 1, c], known[r + 1, c]
                thin = ((above == FREE or above == VISITED)
                        and (below == FREE or below == VISITED))
            if thin:
                run_length = run_length + 1 if run_end == c - 1 else 1
                run_end = c
                continue
            if run_end == c - 1 and run_length > 0:  # a run ended at c - 1
                start = c - run_length
                gap = start - previous_end - 1
                if (previous_length >= jamb and run_length >= jamb and 1 <= gap <= widest):
                    open_gap = True
                    for g in range(previous_end + 1, start):
                        if known[r, g] != FREE and known[r, g] != VISITED:
                            open_gap = False
                    if open_gap:
                        doors += 1
                previous_length, previous_end = run_length, run_end
                run_length = 0
    return doors


@numba.njit(cache=True)
def _clutter(known: np.ndarray) -> Tuple[int, int]:
    """Return (known traversable cells, those with a known obstacle as 4-neighbour)."""
    rows, cols = known.shape
    traversable = 0
    at_edge = 0
    for r in range(rows):
        for c in range(cols):
            if known[r, c] != FREE and known[r, c] != VISITED:
                continue
            traversable += 1
            if ((r > 0 and known[r - 1, c] == OBSTACLE)
                    or (r < rows - 1 and known[r + 1, c] == OBSTACLE)
                    or (c > 0 and known[r, c - 1] == OBSTACLE)
                    or (c < cols - 1 and known[r, c + 1] == OBSTACLE)):
                at_edge += 1
    return traversable, at_edge


def floor_signs(known: np.ndarray) -> Tuple[int, int, int]:
    """Return (doors, known traversable cells, those beside a known obstacle) of `known`."""
    grid = np.ascontiguousarray(known, dtype=np.uint8)
    doors = (_doors_along_rows(grid, DOOR_WIDTHS[1], DOOR_JAMB)
             + _doors_along_rows(np.ascontiguousarray(grid.T), DOOR_WIDTHS[1], DOOR_JAMB))
    traversable, at_edge = _clutter(grid)
    return doors, traversable, at_edge


def looks_like_a_floor(known: np.ndarray) -> bool:
    """Return whether the known map shows a door or a cluttered floor (the first two signs)."""
    doors, traversable, at_edge = floor_signs(known)
    return doors > 0 or any(traversable >= cells and at_edge >= share * traversable
                            for cells, share in ((CLUTTER_CELLS, CLUTTER_SHARE),
                                                 (EARLY_CLUTTER_CELLS, EARLY_CLUTTER_SHARE)))


def game_pays(moves: int, moves_without_new_cell: int) -> bool:
    """Return whether a game's own play shows a floor: the module's third sign.

    `moves` are the moves made since the game began, `moves_without_new_cell` those of them that
    found no new cell (onto a visited cell, or a bump).
    """
    return (moves_without_new_cell >= PAID_MOVES
            and moves_without_new_cell >= PAID_SHARE * moves)


def warm_up() -> None:
    """Compile the rule now (or load it from numba's cache), not at the first decision."""
    looks_like_a_floor(np.zeros((3, 3), dtype=np.uint8))
