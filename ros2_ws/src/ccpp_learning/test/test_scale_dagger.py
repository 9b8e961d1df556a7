"""ccpp-train-scale: DAgger rounds of the multi-scale network, checkpointed and resumable."""

import csv

import numpy as np

from ccpp_learning.scale_dagger import label_round, main, round_episodes, ScaleConfig
from ccpp_planner.dqn.policy_file import load_policy


def test_each_round_draws_fresh_maps_of_every_family_away_from_the_held_out_seeds():
    config = ScaleConfig(games=6, families='thesis:10,garden:16,rooms:20')
    first, second = round_episodes(config, 0), round_episodes(config, 1)
    assert [e.obstacles.shape for e in first] == [(10, 10)] * 2 + [(16, 16)] * 2 + [(20, 20)] * 2
    assert not any((a.obstacles == b.obstacles).all() for a, b in zip(first, second))
    assert all(int(e.map_id.split('-')[1]) >= 1000 for e in first + second)


def test_the_teacher_never_names_a_blocked_move_best():
    episodes = round_episodes(ScaleConfig(games=2, families='garden:12'), 0)
    planes, features, scores = label_round(None, episodes, 0.0, 1, 0)
    assert planes.dtype == np.uint8 and planes.shape[1:] == (20, 11, 11)
    assert len(planes) == len(features) == len(scores) > 50
    assert (~np.isnan(scores)).any(axis=1).all()  # every state has a legal move


def test_a_run_resumes_after_its_last_round_and_exports_a_loadable_policy(tmp_path):
    common = ['--run-name', 'tiny', '--games', '2', '--families', 'thesis:10',
              '--eval-maps', '1', '--epochs', '2', '--runs', str(tmp_path)]
    assert main(common + ['--rounds', '1']) == 0
    assert main(common + ['--rounds', '2']) == 0
    with open(tmp_path / 'tiny' / 'rounds.csv') as stream:
        rounds = [int(row['round']) for row in csv.DictReader(stream)]
    assert rounds == [0, 1]
    _, spec, sidecar = load_policy(tmp_path / 'tiny' / 'policy.pt')
    assert spec.version == 3 and sidecar['trained_by'] == 'ccpp-train-scale'


def test_a_planner_teacher_names_exactly_its_own_move_best_in_every_state():
    episodes = round_episodes(ScaleConfig(games=2, families='garden:12,rooms:16'), 1)
    _, _, scores = label_round(None, episodes, 0.2, 1, 0, teacher='warnsdorff-bt')
    legal = ~np.isnan(scores)
    assert (np.nansum(scores, axis=1) == 1.0).all()
    assert ((scores == 1.0) <= legal).all() and legal.sum(axis=1).min() >= 1


def test_the_tie_teacher_changes_only_warnsdorff_bts_ties_and_breaks_them_on_the_true_map():
    from ccpp_learning.teachers import TieBreakTeacher
    from ccpp_planner.game.coverage_game import CoverageGames
    from ccpp_planner.game.grid import neighbour
    from ccpp_planner.game.search import onward_degree
    from ccpp_planner.policies.classical import is_unvisited_free, WarnsdorffPlanner
    from ccpp_planner.policies.play import play_games

    episode = round_episodes(ScaleConfig(games=1, families='garden:16'), 3)[0]
    game = CoverageGames(1, 16, 16)
    game.reset_game(0, episode.obstacles, episode.start, episode.budget)
    teacher, planner = TieBreakTeacher(episode.obstacles), WarnsdorffPlanner()
    start = (int(game.robot[0, 0]), int(game.robot[0, 1]))
    teacher.reset(game.known[0], start, episode.budget)
    planner.reset(game.known[0], start, episode.budget)
    differed = 0

    def decide(live):
        nonlocal differed
        known, left = game.known[0], int(game.budget_left[0])
        robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
        own, taught = planner.act(known, robot, left), teacher.act(known, robot, left)
        if own != taught:
            differed += 1
            # Only a tie may differ: both moves onto unvisited cells with the fewest onward cells.
            degrees = {a: onward_degree(known, neighbour(robot, a), robot) for a in range(4)
                       if is_unvisited_free(known, neighbour(robot, a))}
            assert own in degrees and taught in degrees
            assert degrees[own] == degrees[taught] == min(degrees.values())
            planner.moved(taught)
        return np.array([taught])
    play_games(game, decide)
    assert teacher.ties > 0 and differed > 0
