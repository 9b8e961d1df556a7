"""ccpp-train: presets train, export, reload and play; exports match; resume goes on; bad files."""

import json

import numpy as np
import pytest
import torch

from ccpp_learning.replay import NStepReturns
from ccpp_learning.train import main as train_main
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import EgocentricObservation, ThesisObservation
from ccpp_planner.dqn.policy_file import load_policy, PolicyFileError
from ccpp_planner.game.coverage_game import replay_path
from ccpp_planner.game.maps import garden_episodes, thesis_episodes
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy

SMOKE = ['--total-steps', '320', '--learning-starts', '64', '--eval-every', '160',
         '--eval-maps', '4', '--checkpoint-every', '160', '--buffer-size', '1000',
         '--batch-size', '32', '--num-games', '4', '--demo-transitions', '200',
         '--pretrain-updates', '20', '--n-step', '1']


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    runs = tmp_path_factory.mktemp('runs')
    for preset in ('ccpp', 'thesis'):
        assert train_main(['--preset', preset, '--run-name', preset, '--runs', str(runs)]
                          + SMOKE) == 0
    return runs


@pytest.mark.parametrize('preset, policy', [('ccpp', 'dqn'), ('ccpp', 'dqn+safety'),
                                            ('thesis', 'dqn-thesis')])
def test_each_preset_trains_exports_reloads_and_plays_legal_games(trained, preset, policy):
    run = trained / preset
    for name in ('policy.pt', 'policy.json', 'learning_curve.png', 'progress.csv',
                 'checkpoint.pt'):
        assert (run / name).is_file(), name
    sidecar = json.loads((run / 'policy.json').read_text())
    assert sidecar['preset'] == preset and sidecar['actions'] == ['up', 'down', 'left', 'right']
    assert 0.0 <= sidecar['evaluation']['coverage_mean'] <= 1.0
    agent = make_policy(policy, model=run / 'policy.pt')
    for episode in thesis_episodes(3, seed=4):
        result = play_episode(agent, episode)
        replay_path(episode, result.path)
        assert result.moves <= episode.budget


def test_safety_layer_never_bumps_and_covers_a_garden(trained):
    agent = make_policy('dqn+safety', model=trained / 'ccpp' / 'policy.pt')
    for episode in garden_episodes(2, seed=3, size=16):
        episode.budget = 20 * int(episode.reachable.sum())
        result = play_episode(agent, episode)
        assert result.bumps == 0
        assert result.complete


def test_exported_model_gives_the_python_networks_q_values(trained):
    for preset, observation in (('ccpp', EgocentricObservation()),
                                ('thesis', ThesisObservation(10, batch=8))):
        module, spec, _ = load_policy(trained / preset / 'policy.pt')
        network = make_network(spec)
        state = torch.load(trained / preset / 'best_network.pt')
        network.load_state_dict(state)
        network.eval()
        episodes = thesis_episodes(8, seed=21)
        known = np.stack([np.where(e.obstacles, 2, 1).astype(np.uint8) for e in episodes])
        robot = np.array([e.start for e in episodes])
        planes, features = observation.build(known, robot, np.full(8, 100))
        planes_t, features_t = torch.from_numpy(planes).float(), torch.from_numpy(features)
        with torch.no_grad():
            assert torch.allclose(module(planes_t, features_t), network(planes_t, features_t),
                                  atol=1e-5)


def test_resume_continues_the_step_counter_and_the_replay_memory(tmp_path, capsys):
    args = ['--preset', 'ccpp', '--run-name', 'r', '--runs', str(tmp_path)] + SMOKE
    assert train_main(args) == 0
    first = torch.load(tmp_path / 'r' / 'checkpoint.pt', weights_only=False)
    capsys.readouterr()
    more = [a if a != '320' else '640' for a in args]
    assert train_main(more + ['--resume']) == 0
    out = capsys.readouterr().out
    assert f'resumed {tmp_path / "r"} at step {first["step"]}, 320 transitions' in out
    second = torch.load(tmp_path / 'r' / 'checkpoint.pt', weights_only=False)
    assert second['step'] >= 640 > first['step']
    replay = np.load(tmp_path / 'r' / 'replay.npz')
    assert int(replay['meta'][2]) == 640


def test_fine_tuning_starts_from_the_given_weights(trained, tmp_path):
    weights = trained / 'ccpp' / 'best_network.pt'
    args = ['--preset', 'ccpp', '--run-name', 'f', '--runs', str(tmp_path), '--init-weights',
            str(weights), '--total-steps', '0', '--pretrain-updates', '0',
            '--demo-transitions', '50', '--eval-maps', '2', '--num-games', '2']
    assert train_main(args) == 0
    module, spec, _ = load_policy(tmp_path / 'f' / 'policy.pt')
    network = make_network(spec)
    network.load_state_dict(torch.load(weights))
    network.eval()
    planes, features = torch.rand(5, spec.planes, spec.height, spec.width), torch.rand(5, 30)
    with torch.no_grad():
        assert torch.allclose(module(planes, features), network(planes, features), atol=1e-5)
    thesis = trained / 'thesis' / 'best_network.pt'
    with pytest.raises(ValueError, match='do not fit'):
        train_main(args[:7] + [str(thesis)] + args[8:])


def test_n_step_returns_sum_discounted_rewards_and_stop_at_the_episode_end():
    returns = NStepReturns(games=1, n=3, gamma=0.5)
    planes, features = np.zeros((1, 1, 1, 1)), np.zeros((1, 1))
    blocked = np.zeros((1, 4), dtype=bool)
    emitted = []
    for t, (reward, done) in enumerate([(1.0, False), (2.0, False), (4.0, False), (8.0, True)]):
        ready = returns.push(planes + t, features, np.array([t]), np.array([reward]),
                             planes + t + 1, features, blocked, np.array([done]))
        if ready is not None:
            emitted += list(zip(ready.actions, ready.rewards, ready.next_planes[:, 0, 0, 0],
                                ready.dones, ready.discounts))
    # (first action, n-step reward, state it bootstraps from, done, discount)
    assert emitted == [(0, 1 + 0.5 * 2 + 0.25 * 4, 3, 0.0, 0.125),
                       (1, 2 + 0.5 * 4 + 0.25 * 8, 4, 1.0, 0.125),
                       (2, 4 + 0.5 * 8, 4, 1.0, 0.25), (3, 8.0, 4, 1.0, 0.5)]


def test_pre_training_on_demonstrations_makes_the_network_act_like_its_demonstrator(tmp_path):
    from ccpp_learning.train import demonstrations, parse_config
    # warnsdorff-bt rather than the preset's slower warnsdorff-rollout: any demonstrator will do.
    args = ['--preset', 'ccpp', '--run-name', 'd', '--runs', str(tmp_path), '--demonstrator',
            'warnsdorff-bt', '--total-steps', '16', '--demo-transitions', '4000',
            '--pretrain-updates', '400', '--eval-maps', '4', '--learning-starts', '10000']
    assert train_main(args) == 0
    config, _, _ = parse_config(args[:-8] + ['--seed', '99', '--demo-transitions', '1000'])
    held_out = demonstrations(config, EgocentricObservation(), EgocentricObservation().spec)
    module, _, _ = load_policy(tmp_path / 'd' / 'policy.pt')
    with torch.no_grad():
        q = module(torch.from_numpy(held_out.columns.planes).float(),
                   torch.from_numpy(held_out.columns.features))
    agreement = float((q.argmax(dim=1).numpy() == held_out.columns.actions).mean())
    assert agreement > 0.8, f'the network makes the demonstrated move in {agreement:.0%} of states'


def test_loader_names_the_file_on_missing_corrupt_or_mismatched_policies(trained, tmp_path):
    with pytest.raises(PolicyFileError, match='does not exist'):
        load_policy(tmp_path / 'none.pt')
    corrupt = tmp_path / 'corrupt.pt'
    corrupt.write_bytes(b'not a model')
    (tmp_path / 'corrupt.json').write_text((trained / 'ccpp' / 'policy.json').read_text())
    with pytest.raises(PolicyFileError, match='corrupt.pt is not a readable TorchScript'):
        load_policy(corrupt)
    mismatched = tmp_path / 'mismatched.pt'
    mismatched.write_bytes((trained / 'ccpp' / 'policy.pt').read_bytes())
    sidecar = json.loads((trained / 'ccpp' / 'policy.json').read_text())
    sidecar['actions'] = ['left', 'right', 'up', 'down']
    (tmp_path / 'mismatched.json').write_text(json.dumps(sidecar))
    with pytest.raises(PolicyFileError, match='mismatched.json: action order'):
        load_policy(mismatched)
    sidecar['actions'] = ['up', 'down', 'left', 'right']
    sidecar['observation']['version'] = 99
    (tmp_path / 'mismatched.json').write_text(json.dumps(sidecar))
    with pytest.raises(PolicyFileError, match='v99'):
        load_policy(mismatched)
