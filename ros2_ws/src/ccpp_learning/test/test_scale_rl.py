"""ccpp-finetune-scale: RL fine-tuning of the v3 network with the finish-early reward."""

import csv

import numpy as np

from ccpp_learning.dagger import save_labels
from ccpp_learning.scale_dagger import label_round, round_episodes, ScaleConfig
from ccpp_learning.scale_rl import FINISH_EARLY, main
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import MultiScaleObservation
from ccpp_planner.dqn.policy_file import export_policy, load_policy
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.grid import DOWN, LEFT, RIGHT, UP


def test_the_return_counts_only_the_moves_beyond_one_a_cell():
    games = CoverageGames(1, 4, 4, rewards=FINISH_EARLY)
    games.reset_game(0, np.zeros((4, 4), dtype=bool), (0, 0), 100)
    rewards = [float(games.step(np.array([action]))[0][0])
               for action in (RIGHT, LEFT, DOWN, UP, UP)]
    # new cell, back onto the start, new cell, back, a bump across the border
    assert rewards == [0.0, -1.0, 0.0, -1.0, -2.0]


def test_a_run_from_the_shipped_v3_logs_its_evaluations_and_exports_a_loadable_policy(tmp_path):
    episodes = round_episodes(ScaleConfig(games=1, families='garden:12'), 0)
    save_labels(tmp_path / 'labels.npz', label_round(None, episodes, 0.0, 1, 0,
                                                     teacher='warnsdorff-bt'))
    assert main(['--run-name', 'tiny', '--runs', str(tmp_path), '--init', 'ccpp_v3_scale.pt',
                 '--anchor', str(tmp_path / 'labels.npz'),
                 '--sides', '12', '--games', '4', '--total-steps', '800',
                 '--learning-starts', '200', '--value-warmup', '5', '--eval-every', '400',
                 '--eval-maps', 'garden:1:21:12']) == 0
    with open(tmp_path / 'tiny' / 'progress.csv') as stream:
        steps = [int(row['step']) for row in csv.DictReader(stream)]
    assert len(steps) == 2 and 400 <= steps[0] < steps[1]
    _, loaded, sidecar = load_policy(tmp_path / 'tiny' / 'policy.pt')
    assert loaded.version == 3 and sidecar['trained_by'] == 'ccpp-finetune-scale'


def test_an_ensemble_is_fine_tuned_whole_and_exported_as_one(tmp_path):
    spec = MultiScaleObservation().spec
    start = export_policy(make_network(spec, 2), spec, tmp_path / 'two.pt')
    assert main(['--run-name', 'pair', '--runs', str(tmp_path), '--init', str(start),
                 '--sides', '12', '--games', '4', '--total-steps', '600',
                 '--learning-starts', '200', '--value-warmup', '5', '--eval-every', '300',
                 '--eval-maps', 'garden:1:21:12']) == 0
    _, _, sidecar = load_policy(tmp_path / 'pair' / 'policy.pt')
    assert sidecar['members'] == 2 and sidecar['trained_by'] == 'ccpp-finetune-scale'
