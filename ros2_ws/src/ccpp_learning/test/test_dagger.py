"""DAgger: the rollout planner's move scores label the network's own states; training uses them."""

import numpy as np
import pytest
import torch

from ccpp_learning.dagger import label_round, set_margin_loss
from ccpp_learning.train import main as train_main
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import thesis_episodes
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.dqn import default_model
from ccpp_planner.policies.registry import make_policy


def test_rollout_planner_takes_a_move_whose_score_is_best_and_scores_no_blocked_move():
    planner, scorer = make_policy('warnsdorff-rollout'), make_policy('warnsdorff-rollout')
    for episode in thesis_episodes(3, seed=5):
        game = CoverageGames(1, 10, 10)
        game.reset_game(0, episode.obstacles, episode.start, episode.budget)
        robot = tuple(int(v) for v in game.robot[0])
        planner.reset(game.known[0], robot, episode.budget)
        while not game.done[0]:
            known, left = game.known[0], int(game.budget_left[0])
            scores = scorer.move_scores(known, robot, left)
            assert (np.isnan(scores) == blocked_moves(known, robot)).all()
            move = planner.act(known, robot, left)
            assert scores[move] == np.nanmax(scores)
            game.step(np.array([move]))
            robot = tuple(int(v) for v in game.robot[0])


def test_margin_loss_is_zero_once_a_best_move_beats_every_worse_move_by_the_margin():
    nan = float('nan')
    scores = torch.tensor([[5.0, 5.0, 3.0, nan],    # two best moves, one worse, one blocked
                           [2.0, 2.0, 2.0, 2.0]])   # all moves equal: nothing to learn
    ties_ranked_either_way = torch.tensor([[1.0, 0.0, 0.5, 0.5], [0.0, 3.0, 1.0, 2.0]])
    assert float(set_margin_loss(ties_ranked_either_way, scores, margin=0.5)) == 0.0
    worse_on_top = torch.tensor([[1.0, 0.0, 1.2, 0.5], [0.0, 0.0, 0.0, 0.0]])
    # (1.2 + 0.5 − 1.0) in the first state, nothing in the second, averaged over both
    assert abs(float(set_margin_loss(worse_on_top, scores, margin=0.5)) - 0.35) < 1e-6
    blocked_on_top = torch.tensor([[1.0, 0.0, 0.0, 1.4], [0.0, 0.0, 0.0, 0.0]])
    assert abs(float(set_margin_loss(blocked_on_top, scores, margin=0.5)) - 0.45) < 1e-6


def test_labels_are_the_same_whatever_the_number_of_labelling_processes():
    one = label_round(default_model(), 'warnsdorff-rollout', 3, 11, explore=0.2, jobs=1)
    two = label_round(default_model(), 'warnsdorff-rollout', 3, 11, explore=0.2, jobs=2)
    assert len(one[2]) > 100
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow
def test_dagger_rounds_teach_the_labeller_and_resume_after_the_last_finished_round(
        tmp_path, capsys):
    args = ['--preset', 'ccpp', '--run-name', 'g', '--runs', str(tmp_path), '--total-steps', '0',
            '--demo-transitions', '0', '--eval-maps', '3', '--dagger-games', '6',
            '--dagger-epochs', '30', '--dagger-learning-rate', '1e-3', '--dagger-rounds', '2']
    assert train_main(args) == 0
    rows = (tmp_path / 'g' / 'dagger.csv').read_text().splitlines()[1:]
    assert len(rows) == 2
    first = dict(zip(['round', 'labels', 'before', 'after'], rows[0].split(',')))
    # A fresh network knows nothing of the labeller; on the states it met it now agrees with it.
    assert float(first['after']) > max(0.8, float(first['before']) + 0.2), rows[0]
    capsys.readouterr()
    assert train_main(args[:-1] + ['3', '--resume']) == 0
    out = capsys.readouterr().out
    assert 'DAgger round 0: resumed' in out and 'DAgger round 1: resumed' in out
    rows = (tmp_path / 'g' / 'dagger.csv').read_text().splitlines()[1:]
    assert [row.split(',')[0] for row in rows] == ['0', '1', '2']
    assert int(rows[2].split(',')[1]) > int(rows[1].split(',')[1])  # labels aggregate
    make_policy('dqn+safety', model=tmp_path / 'g' / 'policy.pt')


def test_dagger_rounds_on_the_thesis_preset_are_refused_before_any_training(tmp_path):
    with pytest.raises(ValueError, match='needs the ccpp preset'):
        train_main(['--preset', 'thesis', '--runs', str(tmp_path), '--dagger-rounds', '1'])
    assert not (tmp_path / 'thesis').exists()
