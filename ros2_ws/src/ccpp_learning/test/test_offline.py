"""The offline reference: a covering walk on the true map, the row every planner is measured by."""

import numpy as np
import pytest

from ccpp_learning.bench import main as bench_main
from ccpp_learning.evaluation import ratio_to, sign_test
from ccpp_learning.offline import covering_walk, OfflineTour
from ccpp_planner.game.maps import Episode, parse_map_spec
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy


def assert_is_a_walk(obstacles, start, walk):
    here = start
    for cell in walk:
        assert abs(cell[0] - here[0]) + abs(cell[1] - here[1]) == 1, f'{here} -> {cell} is no move'
        assert not obstacles[cell], f'the walk enters the obstacle {cell}'
        here = cell


@pytest.mark.parametrize('spec', ['thesis:4:3', 'garden:2:5:20', 'field:1:5:24', 'rooms:1:5:24'])
def test_the_walk_visits_every_reachable_cell_by_moves_on_free_cells(spec):
    for episode in parse_map_spec(spec):
        walk = covering_walk(episode.obstacles, episode.start, seconds=1.0)
        assert_is_a_walk(episode.obstacles, episode.start, walk)
        visited = {episode.start, *walk}
        assert visited == {tuple(c) for c in np.argwhere(episode.reachable).tolist()}


def test_an_open_rectangle_is_covered_without_a_single_revisit():
    obstacles = np.zeros((6, 9), dtype=bool)
    walk = covering_walk(obstacles, (2, 4), seconds=1.0)
    # From an inner cell of a 6 x 9 rectangle a Hamiltonian path exists: 53 moves for 54 cells.
    assert len(walk) == 53 and len(set(walk)) == 53


def test_offline_needs_the_true_map_before_a_game():
    episode = next(parse_map_spec('thesis:1:0'))
    with pytest.raises(RuntimeError, match='true map'):
        play_episode(OfflineTour(), episode)
    result = play_episode(OfflineTour(seconds=1.0).for_episode(episode), episode,
                          budget=10_000)
    assert result.complete and result.bumps == 0


def test_no_online_planner_needs_fewer_moves_than_the_offline_walk():
    episodes = list(parse_map_spec('thesis:6:21'))
    offline = [play_episode(OfflineTour(seconds=1.0).for_episode(e), e, budget=10_000)
               for e in episodes]
    greedy = [play_episode(make_policy('warnsdorff-bt'), e, budget=10_000) for e in episodes]
    ratio = ratio_to(greedy, offline)
    assert ratio['games'] == 6 and ratio['ratio'] >= 1.0
    assert ratio_to(offline, offline)['ratio'] == 1.0
    test = sign_test(offline, greedy)
    assert test['worse'] == 0 and test['better'] + test['ties'] == 6


def test_the_sign_test_refuses_results_of_different_games():
    a = play_episode(make_policy('greedy'), Episode('a', np.zeros((4, 4), bool), (0, 0), 40))
    b = play_episode(make_policy('greedy'), Episode('b', np.zeros((4, 4), bool), (0, 0), 40))
    with pytest.raises(ValueError, match='episodes differ'):
        sign_test([a], [b])


def test_the_benchmark_table_reports_each_planner_against_offline(tmp_path, capsys):
    assert bench_main(['--maps', 'garden:2:3:16', '--policies', 'warnsdorff-bt,dqn+safety,offline',
                       '--curve-budgets', '', '--offline-seconds', '1', '--out',
                       str(tmp_path)]) == 0
    import json
    document = json.loads((tmp_path / 'results.json').read_text())
    summary = document['summary']
    assert summary['offline']['offline_ratio'] == 1.0
    assert summary['warnsdorff-bt']['offline_ratio'] >= 1.0
    assert 'moves ÷ offline' in (tmp_path / 'results.md').read_text()
    [comparison] = document['comparisons']
    assert comparison['policy'] == 'dqn+safety' and comparison['against'] == 'warnsdorff-bt'
    assert comparison['better'] + comparison['worse'] + comparison['ties'] == 2
