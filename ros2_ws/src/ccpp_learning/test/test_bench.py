"""ccpp-bench writes the table, every path, and the figures; the paths replay to its numbers."""

import json
from pathlib import Path

import pytest

from ccpp_learning.bench import main
from ccpp_planner.game.coverage_game import replay_path
from ccpp_planner.game.maps import load_scenarios, thesis_episodes

PLANNER = Path(__file__).resolve().parents[2] / 'ccpp_planner'  # the scenarios ship with it


@pytest.mark.slow
def test_bench_results_replay_and_rank_naive_below_backtracking(tmp_path, capsys):
    code = main(['--maps', 'thesis:12:123', '--out', str(tmp_path), '--curve-maps', '5',
                 '--curve-budgets', '40,150', '--examples', '2'])
    assert code == 0
    assert '| greedy |' in capsys.readouterr().out
    document = json.loads((tmp_path / 'results.json').read_text())
    episodes = {e.map_id: e for e in thesis_episodes(12, 123)}
    for policy, results in document['episodes'].items():
        assert len(results) == 12
        for result in results:
            derived = replay_path(episodes[result['map_id']], result['path'])
            assert derived['covered'] == result['covered'], policy
            assert derived['revisits'] == result['revisits'], policy
            assert derived['moves'] == result['moves'] <= result['budget'], policy
    coverage = {p: s['coverage_mean'] for p, s in document['summary'].items()}
    assert coverage['spiral'] < coverage['spiral-bt'] - 0.1
    assert coverage['boustrophedon'] < coverage['boustrophedon-bt'] - 0.1
    assert coverage['random'] < coverage['spiral']
    assert document['coverage_vs_budget']['coverage']['greedy'][0] < \
        document['coverage_vs_budget']['coverage']['greedy'][1]
    for picture in ('trajectories.png', 'coverage_vs_budget.png'):
        assert (tmp_path / picture).read_bytes()[:4] == b'\x89PNG'
    assert '| policy |' in (tmp_path / 'results.md').read_text()


def test_basement_scenario_runs_and_draws_the_map(tmp_path):
    scenario = PLANNER / 'scenarios' / 'basement.yaml'
    code = main(['--scenarios', str(scenario), '--policies', 'greedy,spiral-bt',
                 '--out', str(tmp_path), '--curve-budgets', ''])
    assert code == 0
    document = json.loads((tmp_path / 'results.json').read_text())
    episodes = load_scenarios(scenario, 0.5)
    for result, episode in zip(document['episodes']['greedy'], episodes):
        assert result['covered'] == result['reachable'] == episode.reachable.sum()
        replay_path(episode, result['path'])
    assert (tmp_path / 'trajectories.png').stat().st_size > 10000


def test_bad_arguments_give_a_clear_error(capsys):
    assert main(['--policies', 'greedy,astar']) == 2
    assert 'unknown policy' in capsys.readouterr().err
    assert main(['--maps', 'thesis:x:1']) == 2


def test_games_split_over_processes_give_the_results_of_one_process(tmp_path):
    outcomes = []
    for jobs in ('1', '2'):
        out = tmp_path / jobs
        assert main(['--maps', 'thesis:12:5', '--policies', 'greedy,warnsdorff-bt', '--jobs',
                     jobs, '--out', str(out), '--curve-budgets', '30', '--curve-maps', '6']) == 0
        document = json.loads((out / 'results.json').read_text())
        outcomes.append(({p: [r['path'] for r in rs] for p, rs in document['episodes'].items()},
                         document['coverage_vs_budget']['coverage']))
    assert outcomes[0] == outcomes[1]
    with pytest.raises(SystemExit):
        main(['--jobs', '0'])


def test_no_examples_writes_the_results_without_a_drawing(tmp_path):
    code = main(['--maps', 'thesis:4:9', '--policies', 'greedy', '--curve-budgets', '',
                 '--examples', '0', '--out', str(tmp_path)])
    assert code == 0
    document = json.loads((tmp_path / 'results.json').read_text())
    assert len(document['episodes']['greedy']) == 4
    assert not (tmp_path / 'trajectories.png').exists()
