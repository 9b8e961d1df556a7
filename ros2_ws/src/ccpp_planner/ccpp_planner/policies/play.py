"""The one play loop: step a batch of coverage games with their policies until they are over.

Every caller plays through `play_games`: the rollout planners' simulated games, `play_episode`
(the benchmark's and the tests' one game), DAgger and the training collector
(ccpp_learning.collector). `decide` chooses the
moves of the live games; `on_move` sees each batched move; `restart` starts new episodes in games
that ended (training plays on for ever); `until` ends the loop early.
"""

from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field
import time
from typing import Callable, List, NamedTuple, Optional, Tuple

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames, RewardConfig
from ccpp_planner.game.maps import Episode
from ccpp_planner.policies.base import Policy


class Move(NamedTuple):
    """One batched move of every game; entries of games that were already over are zero."""

    actions: np.ndarray
    'Action of each game (int64, one per game).'
    rewards: np.ndarray
    'Reward of each game (float32).'
    done: np.ndarray
    'Whether each game is over after this move.'
    new_cell: np.ndarray
    'Whether the robot of each game landed on a cell it had never visited.'
    bumped: np.ndarray
    'Whether the move of each game was a bump (into an obstacle or across the border).'
    live: np.ndarray
    'Indices of the games that moved.'


Decide = Callable[[np.ndarray], np.ndarray]


def play_games(games: CoverageGames, decide: Decide,
               on_move: Optional[Callable[[Move], None]] = None,
               restart: Optional[Callable[[np.ndarray], None]] = None,
               until: Optional[Callable[[], bool]] = None) -> float:
    """Step `games` until every game is over (or `until()` holds); return seconds spent deciding.

    `decide(live)` returns the actions of the games whose indices are in `live`. With `restart`,
    the games that end in a move are handed to it (it resets them) before the next move.
    """
    thinking = 0.0
    while not (until is not None and until()) and not games.done.all():
        live = np.flatnonzero(~games.done)
        actions = np.zeros(games.batch, dtype=np.int64)
        began = time.perf_counter()
        actions[live] = decide(live)
        thinking += time.perf_counter() - began
        rewards, done, new_cell, bumped = games.step(actions)
        if on_move is not None:
            on_move(Move(actions, rewards, done, new_cell, bumped, live))
        if restart is not None:
            ended = np.flatnonzero(done)
            if len(ended):
                restart(ended)
    return thinking


def policies_decide(games: CoverageGames, policies: List[Policy]) -> Decide:
    """Return a `decide` in which `policies[game]` chooses the moves of each game."""
    kind = type(policies[0])
    # Policies of one class decide together (a network batches its forward passes).
    together = kind.act_together if all(type(p) is kind for p in policies) else (
        Policy.act_together)

    def decide(live: np.ndarray) -> np.ndarray:
        return together([policies[game] for game in live], games.known[live], games.robot[live],
                        games.budget_left[live])
    return decide


def play_out(games: CoverageGames, policies: List[Policy]) -> None:
    """Step every game of `games` with its own policy (`policies[game]`) until all are over."""
    play_games(games, policies_decide(games, policies))


@dataclass
class EpisodeResult:
    """What one policy did on one episode; `path` lists every cell, a bump repeats the cell."""

    map_id: str
    start: Tuple[int, int]
    budget: int
    path: List[Tuple[int, int]]
    moves: int
    bumps: int
    covered: int
    reachable: int
    revisits: int
    reward: float
    seconds_per_step: float
    coverage_after_move: List[int] = field(default_factory=list, repr=False)

    @property
    def coverage(self) -> float:
        """Return the covered fraction of the reachable free cells."""
        return self.covered / self.reachable

    @property
    def complete(self) -> bool:
        """Return whether every reachable free cell was visited."""
        return self.covered == self.reachable

    def to_json(self) -> dict:
        """Return a JSON-ready dict (without the per-move coverage curve)."""
        data = asdict(self)
        data.pop('coverage_after_move')
        data['path'] = [list(cell) for cell in self.path]
        data['start'] = list(self.start)
        return data


def play_episode(policy: Policy, episode: Episode, radius: int = 2,
                 rewards: Optional[RewardConfig] = None,
                 budget: Optional[int] = None,
                 plan_worker: Optional[Executor] = None) -> EpisodeResult:
    """Play one episode with `policy` until it is complete or the budget is spent.

    With `plan_worker`, the policy is told each move's cell as the node's run tells it
    (`Policy.heading_for`), and plans ahead there; the moves are the same.
    """
    budget = episode.budget if budget is None else budget
    rows, cols = episode.obstacles.shape
    game = CoverageGames(1, rows, cols, radius, rewards)
    game.reset_game(0, episode.obstacles, episode.start, budget)
    policy.reset(game.known[0], (int(game.robot[0, 0]), int(game.robot[0, 1])), budget)
    path = [(int(game.robot[0, 0]), int(game.robot[0, 1]))]
    covered_curve = [1]
    total_reward = [0.0]

    def record(move: Move) -> None:
        total_reward[0] += float(move.rewards[0])
        path.append((int(game.robot[0, 0]), int(game.robot[0, 1])))
        covered_curve.append(int(game.covered[0]))
        if plan_worker is not None and not move.done[0]:
            policy.heading_for(path[-1], plan_worker)

    thinking = play_games(game, policies_decide(game, [policy]), on_move=record)
    moves = int(game.moves[0])
    return EpisodeResult(
        map_id=episode.map_id, start=(int(episode.start[0]), int(episode.start[1])),
        budget=budget, path=path, moves=moves,
        bumps=int(game.bumps[0]), covered=int(game.covered[0]),
        reachable=int(game.reachable[0]), revisits=int(game.revisits[0]),
        reward=total_reward[0], seconds_per_step=thinking / max(moves, 1),
        coverage_after_move=covered_curve)
