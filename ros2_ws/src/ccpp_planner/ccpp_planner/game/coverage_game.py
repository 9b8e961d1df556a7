"""The coverage game of the source thesis, stepped for many games at once with numpy.

A robot on a grid of robot-sized cells sees the cells within a square window around it, moves one
cell up, down, left or right per move, and must visit every free cell it can reach before its
movement budget is spent. Cell states follow the thesis: 0 unknown, 1 free, 2 obstacle, 3 visited.
A move into an obstacle or across the border is a *bump*: the robot stays and the move counts.

The axes are those of ccpp_planner.game.grid: row 0 is the +y edge, `up` is row - 1.
"""

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Dict, Optional, Sequence, Tuple

import numpy as np
import yaml

from ccpp_planner.game.grid import ACTION_STEPS, FREE, OBSTACLE, OUTSIDE, UNKNOWN, VISITED


@dataclass(frozen=True)
class RewardConfig:
    """Reward terms of the thesis; defaults in config/coverage_game.yaml."""

    r_coverage: float = 1.0
    'Reward for a move that lands on a cell never visited before.'
    r_obstacle: float = -1.0
    'Reward for a bump: a move into a known or unknown obstacle or across the border.'
    r_movement: float = -0.1
    'Reward for every move (the cost of spending budget).'
    r_end: float = -5.0
    'Reward once, when the budget is spent before every reachable cell is visited.'

    @classmethod
    def from_yaml(cls, path: Path) -> 'RewardConfig':
        """Read the `rewards:` mapping of a YAML file; unknown keys are an error."""
        values = (yaml.safe_load(Path(path).read_text()) or {}).get('rewards', {})
        known = {f.name for f in fields(cls)}
        unknown = set(values) - known
        if unknown:
            raise ValueError(f'{path}: unknown reward terms {sorted(unknown)}; '
                             f'known: {sorted(known)}')
        return cls(**{k: float(v) for k, v in values.items()})


def reachable_cells(obstacles: np.ndarray, start: Tuple[int, int]) -> np.ndarray:
    """Return the free cells 4-connected to `start` (a bool mask of the grid's shape)."""
    from scipy import ndimage
    labels, _ = ndimage.label(~obstacles)
    label = labels[start]
    if label == 0:
        raise ValueError(f'start {tuple(start)} is inside an obstacle')
    return labels == label


class CoverageGames:
    """A batch of coverage games of one grid size, stepped together.

    `known` (batch, rows, cols) is what the robots have sensed, in thesis cell states; `robot`
    (batch, 2) their cells; `moves`, `budget`, `covered`, `reachable`, `bumps`, `revisits` the
    per-game counters. Games are (re)started one by one with `reset_game`.
    """

    def __init__(self, batch: int, rows: int, cols: int, radius: int = 2,
                 rewards: Optional[RewardConfig] = None) -> None:
        if radius < 0:
            raise ValueError('sensing radius must be >= 0')
        self.batch, self.rows, self.cols, self.radius = batch, rows, cols, radius
        self.rewards = rewards or RewardConfig()
        pad = radius + 1  # one more than the window so that a bump target is always inside
        self._pad = pad
        shape = (batch, rows + 2 * pad, cols + 2 * pad)
        self._truth = np.full(shape, OUTSIDE, dtype=np.uint8)
        self._known = np.full(shape, OUTSIDE, dtype=np.uint8)
        self.known = self._known[:, pad:pad + rows, pad:pad + cols]
        self.robot = np.zeros((batch, 2), dtype=np.int64)
        self.moves = np.zeros(batch, dtype=np.int64)
        self.budget = np.zeros(batch, dtype=np.int64)
        self.covered = np.zeros(batch, dtype=np.int64)
        self.reachable = np.ones(batch, dtype=np.int64)
        self.bumps = np.zeros(batch, dtype=np.int64)
        self.revisits = np.zeros(batch, dtype=np.int64)
        self._games = np.arange(batch)
        window = np.arange(-radius, radius + 1)
        self._window_rows = np.repeat(window, window.size)
        self._window_cols = np.tile(window, window.size)

    def reset_game(self, game: int, obstacles: np.ndarray, start: Tuple[int, int],
                   budget: int, known: Optional[np.ndarray] = None) -> None:
        """Start game `game` on a map (bool obstacle grid) at `start` with `budget` moves.

        `known` (thesis cell states) starts the game from what a robot has already sensed and
        visited instead of from an unknown map; it must agree with `obstacles`.
        """
        obstacles = np.asarray(obstacles, dtype=bool)
        if obstacles.shape != (self.rows, self.cols):
            raise ValueError(f'map shape {obstacles.shape} != game shape {(self.rows, self.cols)}')
        if budget < 0:
            raise ValueError('budget must be >= 0')
        pad = self._pad
        inner = (slice(pad, pad + self.rows), slice(pad, pad + self.cols))
        self._truth[game][inner] = np.where(obstacles, OBSTACLE, FREE)
        if known is None:
            self._known[game][inner] = UNKNOWN
        else:
            known = np.asarray(known, dtype=np.uint8)
            if known.shape != obstacles.shape:
                raise ValueError(f'known map shape {known.shape} != map shape {obstacles.shape}')
            if ((known != UNKNOWN) & (obstacles != (known == OBSTACLE))).any():
                raise ValueError('known map disagrees with the obstacles where it was sensed')
            self._known[game][inner] = known
        cell = (int(start[0]), int(start[1]))
        self.reachable[game] = int(reachable_cells(obstacles, cell).sum())
        self.robot[game] = start
        self._known[game, start[0] + pad, start[1] + pad] = VISITED
        self.moves[game] = self.bumps[game] = self.revisits[game] = 0
        self.covered[game] = int((self.known[game] == VISITED).sum())
        self.budget[game] = budget
        self._sense(np.array([game]))

    def _sense(self, games: np.ndarray) -> None:
        """Reveal the window around each robot of `games`: unknown cells take their true state."""
        rows = self.robot[games, 0, None] + self._window_rows + self._pad
        cols = self.robot[games, 1, None] + self._window_cols + self._pad
        index = (games[:, None], rows, cols)
        seen = self._known[index]
        self._known[index] = np.where(seen == UNKNOWN, self._truth[index], seen)

    @property
    def budget_left(self) -> np.ndarray:
        """Return the moves each game may still make."""
        return self.budget - self.moves

    @property
    def complete(self) -> np.ndarray:
        """Return, per game, whether every reachable free cell is visited."""
        return self.covered >= self.reachable

    @property
    def done(self) -> np.ndarray:
        """Return, per game, whether the episode is over: complete or budget spent."""
        return self.complete | (self.moves >= self.budget)

    def step(self, actions: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Make one move in every game; games already over are left unchanged.

        Return (reward, done, new_cell, bumped), one entry per game.
        """
        actions = np.asarray(actions, dtype=np.int64)
        active = ~self.done
        games = self._games
        pad = self._pad
        target = self.robot + ACTION_STEPS[actions]
        bumped = (self._truth[games, target[:, 0] + pad, target[:, 1] + pad] != FREE) & active
        moved = active & ~bumped
        self.robot = np.where(moved[:, None], target, self.robot)
        cell = (games, self.robot[:, 0] + pad, self.robot[:, 1] + pad)
        new_cell = moved & (self._known[cell] != VISITED)
        revisit = moved & ~new_cell
        self._known[cell] = np.where(active, VISITED, self._known[cell])
        self._sense(games[moved])
        self.moves += active
        self.covered += new_cell
        self.bumps += bumped
        self.revisits += revisit
        r = self.rewards
        reward = (r.r_coverage * new_cell + r.r_obstacle * bumped + r.r_movement * active)
        done = self.done
        reward = reward + r.r_end * (active & done & ~self.complete)
        return reward.astype(np.float32), done, new_cell, bumped

    def coverage(self) -> np.ndarray:
        """Return the covered fraction of the reachable free cells, per game."""
        return self.covered / self.reachable


def replay_path(episode, path: Sequence[Sequence[int]]) -> Dict[str, int]:
    """Re-derive covered cells, revisits and bumps of an Episode's recorded path, checking it.

    Raise ValueError when a step is not a 4-connected move or a repeat, or a cell is an obstacle.
    """
    obstacles = episode.obstacles
    cells = [tuple(int(v) for v in cell) for cell in path]
    if cells[0] != tuple(episode.start):
        raise ValueError(f'path starts at {cells[0]}, episode at {episode.start}')
    visited = {cells[0]}
    revisits = bumps = 0
    for before, after in zip(cells, cells[1:]):
        rows, cols = obstacles.shape
        if not (0 <= after[0] < rows and 0 <= after[1] < cols) or obstacles[after]:
            raise ValueError(f'path enters {after}, an obstacle or outside the map')
        distance = abs(after[0] - before[0]) + abs(after[1] - before[1])
        if distance == 0:
            bumps += 1
        elif distance != 1:
            raise ValueError(f'step {before} -> {after} is not a 4-connected move')
        elif after in visited:
            revisits += 1
        visited.add(after)
    return {'moves': len(cells) - 1, 'covered': len(visited), 'revisits': revisits,
            'bumps': bumps}
