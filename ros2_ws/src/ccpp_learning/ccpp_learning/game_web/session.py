"""A person's game and a benchmark replay, on the game's own Python rules; no web code here.

The page never holds the map: it sends moves and draws what the server answers, which is the
known map as `CoverageGames` revealed it ('?' for a cell not yet seen). So the rules are written
once, here in Python, and a player cannot peek.
"""

from dataclasses import dataclass, field
import datetime
import json
import os
from pathlib import Path
import secrets
import threading
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames, replay_path
from ccpp_planner.game.grid import ACTION_STEPS, ACTIONS, FREE, OBSTACLE, OUTSIDE, UNKNOWN, VISITED
from ccpp_planner.game.maps import Episode

PLAY_RECORD_VERSION = 1
'Version of the lines ccpp-game appends to its JSONL file.'
RESULTS_VERSION = 2
'Version of ccpp-bench results.json that the replay reads (2: maps and format_version inside).'

SYMBOLS = {UNKNOWN: '?', FREE: '.', OBSTACLE: '#', VISITED: 'o', OUTSIDE: '#'}
KEYS = {'up': 0, 'down': 1, 'left': 2, 'right': 3}
assert tuple(KEYS) == ACTIONS


class GameError(Exception):
    """A request the game refuses; `status` is the HTTP status the server answers with."""

    def __init__(self, message: str, status: int = 409) -> None:
        super().__init__(message)
        self.status = status


def map_rows(obstacles: np.ndarray) -> List[str]:
    """Return a map as rows of '#' (obstacle) and '.' (free)."""
    return [''.join('#' if cell else '.' for cell in row) for row in np.asarray(obstacles)]


def map_from_rows(rows: Sequence[str]) -> np.ndarray:
    """Return the obstacle grid of `map_rows`' text; raise ValueError on anything else."""
    if not rows or any(len(row) != len(rows[0]) or set(row) - {'#', '.'} for row in rows):
        raise ValueError("a map is equal rows of '#' and '.'")
    return np.array([[c == '#' for c in row] for row in rows], dtype=bool)


def known_rows(known: np.ndarray) -> List[str]:
    """Return the known map as rows of symbols: '?' unknown, '.' free, 'o' visited, '#' blocked."""
    lookup = np.array([SYMBOLS[state] for state in range(5)])
    return [''.join(row) for row in lookup[known]]


@dataclass
class Game:
    """One person's game: the episode, the game's own state, the path with a time per move."""

    index: int
    episode: Episode
    token: str
    game: CoverageGames
    path: List[List[int]]
    actions: List[str] = field(default_factory=list)
    times: List[float] = field(default_factory=list)
    first_move_at: Optional[float] = None
    ended: str = ''

    def view(self) -> Dict:
        """Return what the player may see now: the known map, the robot and the counters."""
        g = self.game
        view = {'token': self.token, 'index': self.index, 'map_id': self.episode.map_id,
                'rows': g.rows, 'cols': g.cols, 'known': known_rows(g.known[0]),
                'robot': [int(g.robot[0, 0]), int(g.robot[0, 1])],
                'budget': int(g.budget[0]), 'budget_left': int(g.budget_left[0]),
                'moves': int(g.moves[0]), 'revisits': int(g.revisits[0]),
                'bumps': int(g.bumps[0]), 'covered': int(g.covered[0]),
                'time_s': self.times[-1] if self.times else 0.0, 'ended': self.ended}
        if self.ended:  # the reachable area is told only when the game is over
            view['reachable'] = int(g.reachable[0])
            view['coverage'] = float(g.coverage()[0])
        return view

    def record(self, player: str) -> Dict:
        """Return the JSONL line of this game."""
        g = self.game
        return {
            'version': PLAY_RECORD_VERSION, 'player': player, 'ended': self.ended,
            'finished_at': datetime.datetime.now(datetime.timezone.utc).isoformat(),
            'episode_index': self.index, 'map_id': self.episode.map_id,
            'map': map_rows(self.episode.obstacles), 'start': list(self.episode.start),
            'budget': int(self.episode.budget), 'path': self.path, 'actions': self.actions,
            'move_times_s': self.times, 'coverage': float(g.coverage()[0]),
            'covered': int(g.covered[0]), 'reachable': int(g.reachable[0]),
            'moves': int(g.moves[0]), 'revisits': int(g.revisits[0]), 'bumps': int(g.bumps[0]),
            'time_s': self.times[-1] if self.times else 0.0}


class PlayBook:
    """The server's games: one at a time, each finished game appended to the JSONL file.

    A second tab that asks for a new game while one is in progress is refused, unless it takes
    over; the game it takes over is appended as 'abandoned', so nothing is lost.
    """

    def __init__(self, episodes: Sequence[Episode], plays: Path, radius: int = 2,
                 player: str = 'human', clock=time.monotonic) -> None:
        if not episodes:
            raise ValueError('no maps to play')
        self.episodes, self.plays, self.radius = list(episodes), Path(plays), radius
        self.player, self.clock = player, clock
        self.current: Optional[Game] = None
        self.next_index = 0
        self.lock = threading.Lock()

    def new_game(self, index: Optional[int] = None, takeover: bool = False) -> Dict:
        """Start the game of episode `index` (default: the next); return its first view."""
        with self.lock:
            if self.current is not None and not self.current.ended:
                if not takeover:
                    raise GameError('a game is in progress in another tab: finish it there, or '
                                    'take it over here (its moves so far are kept as abandoned)')
                self.current.ended = 'abandoned'
                self._append(self.current)
            if index is None:
                index = self.next_index
            if not isinstance(index, int) or not 0 <= index < len(self.episodes):
                raise GameError(f'game index must be 0..{len(self.episodes) - 1}', 400)
            episode = self.episodes[index]
            rows, cols = episode.obstacles.shape
            game = CoverageGames(1, rows, cols, self.radius)
            game.reset_game(0, episode.obstacles, episode.start, episode.budget)
            self.current = Game(index, episode, secrets.token_hex(8), game,
                                [list(map(int, episode.start))])
            self.next_index = (index + 1) % len(self.episodes)
            return self.current.view()

    def move(self, token: str, key: str) -> Dict:
        """Make the move `key` (up, down, left, right) in the game of `token`; return the view."""
        if key not in KEYS:
            raise GameError(f'unknown move {key!r}; moves are {", ".join(KEYS)}', 400)
        with self.lock:
            game = self.current
            if game is None or game.token != token:
                raise GameError('this is not the game in progress: it was taken over by another '
                                'tab, or the server restarted; start a new game')
            if game.ended:
                raise GameError(f'the game is over ({game.ended}); start a new game')
            now = self.clock()
            if game.first_move_at is None:
                game.first_move_at = now  # the timer starts with the first key
            game.game.step(np.array([KEYS[key]]))
            game.actions.append(key)
            game.times.append(round(now - game.first_move_at, 3))
            g = game.game
            game.path.append([int(g.robot[0, 0]), int(g.robot[0, 1])])
            if g.done[0]:
                game.ended = 'complete' if g.complete[0] else 'budget spent'
                self._append(game)
            return game.view()

    def _append(self, game: Game) -> None:
        """Append `game`'s record as one JSONL line, flushed to disk before the answer."""
        self.plays.parent.mkdir(parents=True, exist_ok=True)
        with open(self.plays, 'a', encoding='utf-8') as stream:
            stream.write(json.dumps(game.record(self.player)) + '\n')
            stream.flush()
            os.fsync(stream.fileno())


def read_plays(path: Path) -> List[Dict]:
    """Read a JSONL file of plays; raise ValueError naming the line of a bad or foreign record."""
    records = []
    for number, line in enumerate(Path(path).read_text(encoding='utf-8').splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise ValueError(f'{path}:{number}: not JSON ({error})') from error
        if not isinstance(record, dict) or record.get('version') != PLAY_RECORD_VERSION:
            raise ValueError(f'{path}:{number}: a play record of version '
                             f'{record.get("version") if isinstance(record, dict) else None}; '
                             f'this ccpp-game reads version {PLAY_RECORD_VERSION}')
        records.append(record)
    return records


def episode_of(record: Dict) -> Episode:
    """Return the episode a play record was played on."""
    return Episode(record['map_id'], map_from_rows(record['map']), tuple(record['start']),
                   int(record['budget']))


def check_record(record: Dict) -> Dict[str, int]:
    """Replay a record's path by the game's own rules; raise ValueError where it disagrees."""
    replayed = replay_path(episode_of(record), record['path'])
    for key in ('moves', 'covered', 'revisits', 'bumps'):
        if replayed[key] != record[key]:
            raise ValueError(f'{record["map_id"]}: the record says {key} {record[key]}, the '
                             f'replay of its path {replayed[key]}')
    return replayed


class Replay:
    """A ccpp-bench results.json opened for stepping: the episodes of each policy, with maps."""

    def __init__(self, document: Dict) -> None:
        version = document.get('format_version') if isinstance(document, dict) else None
        if version != RESULTS_VERSION:
            raise GameError(f'a results file of version {version}; this ccpp-game replays '
                            f'version {RESULTS_VERSION} (rerun ccpp-bench to write one)', 400)
        self.document = document
        self.maps = {map_id: map_from_rows(rows) for map_id, rows in document['map_grids'].items()}
        self.radius = int(document.get('radius', 2))

    def index(self) -> Dict:
        """Return the policies and, per episode, its map id and each policy's moves."""
        episodes = self.document['episodes']
        first = next(iter(episodes.values()))
        return {'command': self.document.get('command', ''), 'policies': list(episodes),
                'episodes': [{'index': i, 'map_id': e['map_id'],
                              'moves': {p: episodes[p][i]['moves'] for p in episodes}}
                             for i, e in enumerate(first)]}

    def frames(self, policy: str, index: int) -> Dict:
        """Return the episode's start view and, per move, the cells it changed (old and new).

        The known map at each step comes from the game's own sensing, replayed move by move;
        the page applies the changes forward and undoes them backward.
        """
        try:
            result = self.document['episodes'][policy][index]
        except (KeyError, IndexError, TypeError):
            raise GameError(f'no episode {index} of policy {policy!r} in this results file', 400)
        obstacles = self.maps[result['map_id']]
        rows, cols = obstacles.shape
        game = CoverageGames(1, rows, cols, self.radius)
        path = result['path']
        game.reset_game(0, obstacles, tuple(path[0]), len(path) - 1)
        before = known_rows(game.known[0])
        steps = []
        for here, there in zip(path, path[1:]):
            action = _action_between(here, there, game, obstacles)
            old = game.known[0].copy()
            game.step(np.array([action]))
            changed = np.argwhere(old != game.known[0])
            steps.append({'robot': [int(game.robot[0, 0]), int(game.robot[0, 1])],
                          'cells': [[int(r), int(c), SYMBOLS[int(old[r, c])],
                                     SYMBOLS[int(game.known[0][r, c])]] for r, c in changed],
                          'covered': int(game.covered[0]), 'moves': int(game.moves[0])})
            if [int(game.robot[0, 0]), int(game.robot[0, 1])] != list(there):
                raise GameError(f'the recorded path of {policy} leaves the game at move '
                                f'{len(steps)}', 400)
        return {'policy': policy, 'index': index, 'map_id': result['map_id'], 'rows': rows,
                'cols': cols, 'start': {'known': before, 'robot': list(path[0])},
                'steps': steps, 'reachable': int(game.reachable[0])}


def _action_between(here, there, game: CoverageGames, obstacles: np.ndarray) -> int:
    """Return the action of a recorded step (a bump repeats the cell: any blocked action)."""
    step = (there[0] - here[0], there[1] - here[1])
    if step == (0, 0):
        rows, cols = obstacles.shape
        for action, (d_row, d_col) in enumerate(ACTION_STEPS.tolist()):
            r, c = here[0] + d_row, here[1] + d_col
            if not (0 <= r < rows and 0 <= c < cols) or obstacles[r, c]:
                return action
        raise GameError(f'a bump recorded at {here}, which has no blocked side', 400)
    return ACTION_STEPS.tolist().index(list(step))
