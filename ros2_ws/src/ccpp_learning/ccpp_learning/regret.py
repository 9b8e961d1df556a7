"""The student's departures from its teacher, labelled by their cost (AggreVaTe at the departures).

The student (dqn+safety of a policy file) drives a game beside its teacher, a registered
planner. Wherever its move differs from the teacher's, the teacher plays on from each of the two
moves on the *true* map, with the robot's own sensing, to full coverage. The regret is the moves
to finish after the student's move less those after the teacher's. The teacher is deterministic,
so by the performance difference lemma the regrets of a game add up to the student's moves less
the teacher's own moves in that game (tests/test_tie_study.py holds the code to it).

As labels (Ross and Bagnell 2014, AggreVaTe, restricted to the departures, where a label costs
two rollouts): the move that finishes sooner is best, both where they tie; every other legal move
is worse. ccpp-train-scale's regret rounds (ccpp_learning.scale_dagger) train on them, and
scripts/tie_study.py measures them (docs/benchmark.md §1b).
"""

from pathlib import Path
from typing import Callable, List, Optional, Sequence, Tuple
import zlib

import numpy as np
import torch

from ccpp_learning.teachers import make_teacher, rule_for, teacher_for
from ccpp_planner.dqn.observation import MultiScaleObservation, plans_a_tour
from ccpp_planner.dqn.policy_file import load_policy
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import Episode
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.play import play_games, play_out
from ccpp_planner.policies.registry import make_policy

WORSE = -1e4
('The score of a legal move that is neither of the two played on (lower still where a '
 'continuation costs more than 1e4 moves): below both.')
UNCOVERED = 1000
'The cost of a reachable cell a continuation leaves uncovered when the budget runs out.'
SHARES = 40
'Games are labelled in this many interleaved shares, whatever the workers: the same labels.'


def moves_to_finish(episode: Episode, known: np.ndarray, robot, left: int,
                    first_moves: List[int], teacher: Callable[[], Policy]) -> np.ndarray:
    """Return the moves a fresh `teacher()` needs to finish the true map after each first move.

    A continuation that runs out of budget first (a poor student can leave too little) costs
    its moves and UNCOVERED for each reachable cell it left, so the better move is still known.
    """
    rows, cols = episode.obstacles.shape
    games = CoverageGames(len(first_moves), rows, cols)
    for game in range(len(first_moves)):
        games.reset_game(game, episode.obstacles, robot, left, known)
    games.step(np.array(first_moves))
    players = []
    for game, action in enumerate(first_moves):
        player = teacher()
        player.reset(games.known[game], (int(games.robot[game, 0]), int(games.robot[game, 1])),
                     int(games.budget_left[game]))
        player.moved(action)  # heading and plans as if it had made that move itself
        players.append(player)
    play_out(games, players)
    return games.moves + UNCOVERED * (games.reachable - games.covered)


def play_departures(driver_file: str, teacher: Callable[[], Policy], episode: Episode,
                    each_state: Optional[Callable] = None,
                    label: Callable[[], bool] = lambda: True) -> Tuple[int, List[tuple]]:
    """Play `episode` with dqn+safety of `driver_file` (empty: the shipped set) beside `teacher()`.

    Return the driver's moves and, for each move where the teacher would have made another and
    `label()` says yes, (what `each_state(game)` gave at that state, or the driver's own
    observation (planes (1, C, h, w), features (1, F)) without it, the known map, the robot's
    cell, the driver's move, the teacher's move, the teacher's moves to finish after each of
    the two). `each_state` is called at every state (an observation keeps its heading that way).
    """
    rows, cols = episode.obstacles.shape
    game = CoverageGames(1, rows, cols)
    game.reset_game(0, episode.obstacles, episode.start, episode.budget)
    start = (int(game.robot[0, 0]), int(game.robot[0, 1]))
    driver = make_policy('dqn+safety', model=Path(driver_file)) if driver_file else \
        make_policy('dqn+safety')
    beside = teacher()
    driver.reset(game.known[0], start, episode.budget)
    beside.reset(game.known[0], start, episode.budget)
    found: List[tuple] = []

    def decide(live: np.ndarray) -> np.ndarray:
        seen = each_state(game) if each_state is not None else None
        known, left = game.known[0].copy(), int(game.budget_left[0])
        robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
        planes, features, q = driver.observe(known, robot, left)  # as driver.act does
        action, own = driver.decide(q, known, robot), beside.act(known, robot, left)
        if action != own:
            beside.moved(action)  # it follows the robot, as in the DAgger labels
            if label():
                after = moves_to_finish(episode, known, robot, left, [action, own], teacher)
                found.append((seen if each_state is not None else (planes[None], features[None]),
                              known, robot, action, own, after))
        return np.array([action])
    play_games(game, decide)
    return int(game.moves[0]), found


def departure_labels(driver_file: str, teacher: str, episodes: Sequence[Episode],
                     tie_rule: str = '', keep: float = 1.0) -> Optional[tuple]:
    """Label the driver's departures from the teacher in `episodes`.

    Return (planes, features, regret scores, teacher's-move scores, regrets), one row per
    labelled departure, or None where there is none. Regret scores are minus the moves to
    finish for the two moves played on, WORSE for the other legal moves and NaN for blocked
    ones; the teacher's-move scores are plain DAgger's (1 for its move, 0 for the other legal
    ones) on the same states. `teacher` names a registered planner, or one per map size, and
    `tie_rule` its rule per family, as ccpp-train-scale's options do (`teacher_for`, `rule_for`).

    The observation is v3's, built beside the driver, or, for a v4 driver, the driver's own:
    its tour move is what the driver's own planner would do. `keep` is the share
    of the departures labelled, drawn per game from its map id: a known-tour teacher's two
    rollouts cost about as much as a game of its own.
    """
    torch.set_num_threads(1)
    observation = MultiScaleObservation()
    # A v4 driver's own observation: its tour move is planned by the driver's own planners.
    driver_observes = bool(driver_file) and plans_a_tour(load_policy(Path(driver_file))[1])

    def observe(game):
        return observation.build(game.known[:1], game.robot[:1].copy(),
                                 np.array([int(game.budget_left[0])]))
    kept: List[tuple] = []
    for episode in episodes:
        name = teacher_for(teacher, episode.obstacles.shape, episode.map_id)
        rule = rule_for(tie_rule, episode.map_id)
        observation.reset([0])
        draw = np.random.default_rng(zlib.crc32(episode.map_id.encode()))
        _, found = play_departures(driver_file, lambda: make_teacher(name, rule), episode,
                                   None if driver_observes else observe,
                                   lambda: keep >= 1.0 or bool(draw.random() < keep))
        for (planes, features), known, robot, action, own, after in found:
            worse = np.where(blocked_moves(known, robot), np.nan,
                             min(WORSE, -float(after.max()) - 1.0)).astype(np.float32)
            regret = worse.copy()
            regret[[action, own]] = -after  # the fewer moves to finish, the better
            imitate = np.where(np.isnan(worse), np.nan, 0.0).astype(np.float32)
            imitate[own] = 1.0
            kept.append((planes[0], features[0], regret, imitate, int(after[0] - after[1])))
    return tuple(np.stack([k[i] for k in kept]) for i in range(5)) if kept else None


def shares_of(episodes: Sequence[Episode]) -> List[List[Episode]]:
    """Split `episodes` into SHARES interleaved shares (the large maps spread over them)."""
    return [list(episodes[j::SHARES]) for j in range(SHARES) if episodes[j::SHARES]]
