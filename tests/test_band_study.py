"""The seen-ahead tour of scripts/band_study.py (docs/benchmark.md), as a specification.

Its `plan` mode must be known-tour-ties itself, move for move, or its comparisons compare
nothing; its band must hold only unknown cells next to what the robot has seen.
"""

import numpy as np

from ccpp_planner.game.grid import FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy


def test_the_plan_mode_plays_known_tour_ties_own_game(study_script):
    study = study_script('band_study')
    episode = next(iter(parse_map_spec('rooms:1:21:16')))
    own = play_episode(make_policy('known-tour-ties'), episode)
    seen_ahead = play_episode(study.SeenAheadTour('plan', episode.obstacles.astype(bool)), episode)
    assert own.complete and seen_ahead.path == own.path


def test_the_true_band_covers_the_floor_and_never_enters_an_obstacle(study_script):
    study = study_script('band_study')
    episode = next(iter(parse_map_spec('rooms:1:21:16')))
    result = play_episode(study.SeenAheadTour('band', episode.obstacles.astype(bool)), episode)
    assert result.complete and result.bumps == 0


def test_the_band_is_the_unknown_cells_within_reach_of_the_known_traversable_ones(study_script):
    study = study_script('band_study')
    known = np.full((5, 7), UNKNOWN, dtype=np.int8)
    known[2, 0], known[2, 1] = VISITED, FREE
    known[0, 0] = OBSTACLE  # known: never in the band
    band = study.near_unknown(known, 2)
    assert band[2, 3] and band[1, 2] and band[0, 1] and band[4, 1]
    assert not band[2, 4] and not band[0, 3]  # three steps away
    assert not band[2, 0] and not band[2, 1] and not band[0, 0]  # known cells
    assert known[band].tolist() == [UNKNOWN] * int(band.sum())
    assert FREE not in known[band]
