"""The collector: plays batched coverage games for training, demonstrations and evaluation.

It keeps each game's observation, asks `choose` for the moves of every game from those
observations, plays them through ccpp_planner.policies.play.play_games (the one play loop),
and hands out the named n-step transitions and the episodes that ended. Games that end are
restarted by `new_episode` when one is given (training plays on for ever), else they stay over.
"""

from typing import Callable, NamedTuple, Optional

import numpy as np

from ccpp_learning.replay import NStepReturns, Transitions
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.play import Move, play_games


class Observed(NamedTuple):
    """What `choose` sees of every game before a move."""

    planes: np.ndarray
    features: np.ndarray
    blocked: np.ndarray
    'Per game and move, whether the move leads into a known obstacle or off the map.'


Choose = Callable[[Observed], np.ndarray]


class Collector:
    """Plays `games` with a `choose` rule; see the module docstring."""

    def __init__(self, games: CoverageGames, observation,
                 new_episode: Optional[Callable[[int], None]] = None, n_step: int = 1,
                 gamma: float = 1.0) -> None:
        self.games, self.observation, self.new_episode = games, observation, new_episode
        self.returns = NStepReturns(games.batch, n_step, gamma)
        self.observation.reset(range(games.batch))
        self.observed = self._observe()

    def _observe(self) -> Observed:
        games = self.games
        planes, features = self.observation.build(games.known, games.robot, games.budget_left)
        blocked = np.array([blocked_moves(games.known[g], games.robot[g])
                            for g in range(games.batch)])
        return Observed(planes, features, blocked)

    def play(self, choose: Choose,
             on_transitions: Optional[Callable[[Transitions], None]] = None,
             on_episode_end: Optional[Callable[[int, Move], None]] = None,
             on_move: Optional[Callable[[Move], None]] = None,
             until: Optional[Callable[[], bool]] = None) -> None:
        """Play until every game is over (never, with `new_episode`) or `until()` holds."""
        def decide(live: np.ndarray) -> np.ndarray:
            return np.asarray(choose(self.observed))[live]

        def moved(move: Move) -> None:
            after = self._observe()
            if on_transitions is not None:
                ready = self.returns.push(self.observed.planes, self.observed.features,
                                          move.actions, move.rewards, after.planes,
                                          after.features, after.blocked, move.done)
                if ready is not None:
                    on_transitions(ready)
            if on_episode_end is not None:
                for game in move.live[move.done[move.live]]:
                    on_episode_end(int(game), move)
            self.observed = after
            if on_move is not None:
                on_move(move)

        def restart(ended: np.ndarray) -> None:
            assert self.new_episode is not None
            for game in ended:
                self.new_episode(int(game))
            self.observation.reset(ended)
            self.observed = self._observe()

        play_games(self.games, decide, moved, restart if self.new_episode else None, until)
