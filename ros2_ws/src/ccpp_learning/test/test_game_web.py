"""ccpp-game: a person plays the coverage game in a real browser, and steps through replays.

The browser tests drive Debian's headless Chromium with Playwright; the bad-input tests talk
HTTP to the same Flask app.
"""

import json
from pathlib import Path
import sys

import numpy as np
import pytest

from ccpp_learning.bench import main as bench_main
from ccpp_learning.game_web.cli import main as game_main
from ccpp_learning.game_web.server import create_app
from ccpp_learning.game_web.session import check_record, PlayBook, read_plays, Replay
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.grid import UNKNOWN
from ccpp_planner.game.maps import Episode, parse_map_spec

sys.path.insert(0, str(Path(__file__).resolve().parents[4] / 'tests' / 'helpers'))
from browser_player import board_states, browser, ScriptedPlayer, serve  # noqa: E402, I100


def corridor_episode(budget=6):
    obstacles = np.zeros((3, 8), dtype=bool)
    obstacles[0, 3] = obstacles[2, 6] = True
    return Episode('corridor', obstacles, (1, 0), budget)


def lines(path: Path):
    return path.read_text().splitlines() if path.exists() else []


@pytest.fixture(scope='module')
def chromium():
    with browser() as instance:
        yield instance


@pytest.mark.slow
def test_a_game_played_by_key_presses_is_recorded_as_the_game_replays_it(chromium, tmp_path):
    plays = tmp_path / 'plays.jsonl'
    book = PlayBook([corridor_episode(budget=6)], plays)
    with serve(book) as url:
        page = chromium.new_page()
        page.goto(url)
        page.click('#new-game')
        page.wait_for_function("document.getElementById('map-id').textContent === 'corridor'")
        for key in ['ArrowRight', 'd', 'ArrowUp', 'w', 's', 'ArrowRight']:
            page.keyboard.press(key)
        page.wait_for_function(
            "document.getElementById('message').textContent.startsWith('Game over')")
        assert 'budget spent' in page.inner_text('#message')
    [record] = read_plays(plays)
    assert record['actions'] == ['right', 'right', 'up', 'up', 'down', 'right']
    assert record['bumps'] == 1  # the second 'up' runs into the top border
    assert record['revisits'] == 1  # 'down' goes back to (1, 2)
    assert record['path'][-1] == [1, 3] and record['moves'] == 6
    assert check_record(record)['covered'] == record['covered'] == 5
    times = record['move_times_s']
    assert times[0] == 0.0 and times == sorted(times) and record['time_s'] == times[-1]


@pytest.mark.slow
def test_no_cell_is_in_the_page_before_the_robot_has_seen_it(chromium, tmp_path):
    episode = next(parse_map_spec('garden:1:3:16'))
    book = PlayBook([episode], tmp_path / 'plays.jsonl')
    answers = []
    with serve(book) as url:
        page = chromium.new_page()
        page.on('response', lambda r: answers.append(r.text()) if '/api/' in r.url else None)
        page.goto(url)
        keys = ScriptedPlayer(seed=2).play(page, max_moves=12)
        known, robot = board_states(page)
        html = page.content()
    game = CoverageGames(1, 16, 16)
    game.reset_game(0, episode.obstacles, episode.start, episode.budget)
    for key in keys:
        game.step(np.array([['up', 'down', 'left', 'right'].index(key)]))
    truth = game.known[0]
    assert (known == truth).all(), 'the page shows another map than the game has revealed'
    assert robot == tuple(game.robot[0])
    unseen = truth == UNKNOWN
    assert unseen.sum() > 100 and (episode.obstacles & unseen).any()
    # Neither the DOM nor any answer holds an unseen cell: each cell is '?' until it is seen.
    views = [json.loads(a) for a in answers if a.startswith('{"') and '"known"' in a]
    assert views, 'no view came back'
    for view in views:
        rows = np.array([list(row) for row in view['known']])
        assert (rows[unseen] == '?').all()
    assert 'reachable' not in views[-1] and episode.map_id in html


@pytest.mark.slow
def test_a_replay_steps_forward_and_back_through_two_policies_on_one_game(chromium, tmp_path):
    out = tmp_path / 'bench'
    assert bench_main(['--maps', 'thesis:2:3', '--policies', 'greedy,warnsdorff-bt',
                       '--curve-budgets', '', '--out', str(out)]) == 0
    document = json.loads((out / 'results.json').read_text())
    path = document['episodes']['greedy'][1]['path']
    with serve(PlayBook([corridor_episode()], tmp_path / 'plays.jsonl')) as url:
        page = chromium.new_page()
        page.goto(url)
        page.click('#tab-replay')
        page.set_input_files('#results-file', str(out / 'results.json'))
        page.wait_for_function("document.getElementById('replay-policy').options.length === 2")
        page.select_option('#replay-policy', 'greedy')
        page.select_option('#replay-policy-2', 'warnsdorff-bt')
        page.select_option('#replay-episode', '1')
        page.click('#replay-load')
        page.wait_for_function("document.querySelectorAll('#replay-board-2 .cell').length > 0")
        for _ in range(5):
            page.click('#step-forward')
        page.click('#step-back')
        assert page.inner_text('#step-label').startswith('4 /')
        _, robot = board_states(page, 'replay-board-1')
        assert list(robot) == path[4]
        assert 'greedy' in page.inner_text('#replay-title-1')
        assert 'warnsdorff-bt' in page.inner_text('#replay-title-2')
        known, _ = board_states(page, 'replay-board-1')
    replayed = Replay(document).frames('greedy', 1)
    assert replayed['steps'][3]['robot'] == path[4]
    assert (known != UNKNOWN).sum() < known.size  # the robot saw only part of the map by then


def test_bad_requests_are_refused_with_a_message_and_nothing_is_lost(tmp_path):
    plays = tmp_path / 'plays.jsonl'
    book = PlayBook([corridor_episode(budget=2), corridor_episode(budget=3)], plays)
    client = create_app(book).test_client()
    first = client.post('/api/new', json={}).get_json()
    second_tab = client.post('/api/new', json={})
    assert second_tab.status_code == 409 and 'another tab' in second_tab.get_json()['error']
    assert client.post('/api/move', data='{not json', content_type='application/json'
                       ).status_code == 400
    bad = client.post('/api/move', json={'token': first['token'], 'move': 'jump'})
    assert bad.status_code == 400 and 'up, down, left, right' in bad.get_json()['error']
    assert client.post('/api/move', json={'token': 7}).status_code == 400
    client.post('/api/move', json={'token': first['token'], 'move': 'right'})
    taken = client.post('/api/new', json={'takeover': True}).get_json()
    old_tab = client.post('/api/move', json={'token': first['token'], 'move': 'right'})
    assert old_tab.status_code == 409 and 'taken over' in old_tab.get_json()['error']
    assert [r['ended'] for r in read_plays(plays)] == ['abandoned']
    for _ in range(3):
        client.post('/api/move', json={'token': taken['token'], 'move': 'right'})
    after_end = client.post('/api/move', json={'token': taken['token'], 'move': 'right'})
    assert after_end.status_code == 409 and 'game is over' in after_end.get_json()['error']
    assert [r['ended'] for r in read_plays(plays)] == ['abandoned', 'budget spent']
    assert len(lines(plays)) == 2
    old = client.post('/api/replay/open', json={'format_version': 1, 'episodes': {}})
    assert old.status_code == 400 and 'version 1' in old.get_json()['error']
    assert client.get('/api/replay/frames?policy=x&index=0').status_code == 400
    assert client.get('/nowhere').status_code == 404


def test_the_command_line_refuses_an_unknown_map_spec_and_a_foreign_plays_file(tmp_path, capsys):
    assert game_main(['--maps', 'forest:3:1', '--plays', str(tmp_path / 'p.jsonl')]) == 2
    assert 'unknown kind' in capsys.readouterr().err
    foreign = tmp_path / 'foreign.jsonl'
    foreign.write_text(json.dumps({'version': 9}) + '\n')
    assert game_main(['report', str(foreign), '--out', str(tmp_path / 'r')]) == 2
    assert 'version 9' in capsys.readouterr().err


@pytest.mark.slow
def test_the_report_plays_the_planners_on_the_games_the_person_played(chromium, tmp_path):
    plays = tmp_path / 'plays.jsonl'
    book = PlayBook(list(parse_map_spec('thesis:2:5')), plays, player='scripted (greedy, 10 % '
                    'wander)')
    with serve(book) as url:
        page = chromium.new_page()
        page.goto(url)
        for seed in range(2):
            ScriptedPlayer(seed=seed).play(page)
    out = tmp_path / 'report'
    assert game_main(['report', str(plays), '--policies', 'warnsdorff-bt,greedy', '--out',
                      str(out)]) == 0
    summary = json.loads((out / 'report.json').read_text())['summary']
    assert set(summary) == {'scripted (greedy, 10 % wander)', 'warnsdorff-bt', 'greedy'}
    assert all(s['games'] == 2 for s in summary.values())
    assert (out / 'paths.png').stat().st_size > 10_000
    assert '| warnsdorff-bt | 2 |' in (out / 'report.md').read_text()
