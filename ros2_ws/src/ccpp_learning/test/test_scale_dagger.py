"""ccpp-train-scale: DAgger rounds of the multi-scale network, checkpointed and resumable."""

import csv
import shutil

import numpy as np
import pytest
import torch

from ccpp_learning.dagger import load_labels
from ccpp_learning.regret import departure_labels, shares_of, WORSE
from ccpp_learning.run_files import append_row
from ccpp_learning.scale_dagger import (label_departures, label_round, main, regret_episodes,
                                        round_episodes, rule_for, ScaleConfig,
                                        teacher_for)
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.policy_file import load_policy
from ccpp_planner.policies.tie_rule import save_rule, warnsdorff_order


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
              '--eval-maps', '1', '--eval-size', '16', '--epochs', '2', '--runs', str(tmp_path)]
    assert main(common + ['--rounds', '1']) == 0
    assert main(common + ['--rounds', '2']) == 0
    with open(tmp_path / 'tiny' / 'rounds.csv') as stream:
        rows = list(csv.DictReader(stream))
    assert [int(row['round']) for row in rows] == [0, 1]
    assert all(0.0 <= float(row['unseen_agreement']) <= 1.0 for row in rows)
    _, spec, sidecar = load_policy(tmp_path / 'tiny' / 'policy.pt')
    assert spec.version == 3 and sidecar['trained_by'] == 'ccpp-train-scale'
    # A finished run re-exports the mean of the rounds named.
    assert main(common + ['--rounds', '2', '--ensemble', '0,1']) == 0
    frozen, _, sidecar = load_policy(tmp_path / 'tiny' / 'policy.pt')
    assert sidecar['members'] == 2 and sidecar['rounds'] == [0, 1]
    planes = torch.rand(8, spec.planes, spec.height, spec.width) * 255
    features = torch.rand(8, spec.features)
    rounds = []
    for index in (0, 1):
        network = make_network(spec)
        network.load_state_dict(torch.load(tmp_path / 'tiny' / f'network-{index}.pt'))
        rounds.append(network.eval()(planes, features))
    with torch.no_grad():
        assert torch.allclose(frozen(planes, features), (rounds[0] + rounds[1]) / 2, atol=1e-5)
    with pytest.raises(SystemExit, match=r'no network of round\(s\) \[2\]'):
        main(common + ['--rounds', '2', '--ensemble', '1,2'])


@pytest.mark.parametrize('teacher', ['warnsdorff-bt', 'warnsdorff-ties', 'privileged-ties'])
def test_a_planner_teacher_names_exactly_its_own_move_best_in_every_state(teacher):
    episodes = round_episodes(ScaleConfig(games=2, families='garden:12,rooms:16'), 1)
    _, _, scores = label_round(None, episodes, 0.2, 1, 0, teacher=teacher)
    legal = ~np.isnan(scores)
    assert (np.nansum(scores, axis=1) == 1.0).all()
    assert ((scores == 1.0) <= legal).all() and legal.sum(axis=1).min() >= 1


def test_the_privileged_tie_teacher_settles_some_ties_otherwise_than_the_robots_own_rollouts():
    # warnsdorff-bt drives (no model), so both teachers label the very same states.
    episodes = round_episodes(ScaleConfig(games=2, families='garden:16'), 2)
    _, _, own = label_round(None, episodes, 0.0, 1, 0, teacher='warnsdorff-ties')
    _, _, privileged = label_round(None, episodes, 0.0, 1, 0, teacher='privileged-ties')
    differ = (np.nan_to_num(own) != np.nan_to_num(privileged)).any(axis=1)
    assert 0 < differ.sum() < 0.2 * len(differ)


def test_warnsdorff_learned_teaches_with_the_rule_file_it_is_given(tmp_path):
    # warnsdorff-bt drives, so every teacher labels the same states; the turn order alone is
    # warnsdorff-bt's rule, and the shipped rule settles some ties otherwise.
    rule = tmp_path / 'turn_order.json'
    save_rule(rule, warnsdorff_order())
    episodes = round_episodes(ScaleConfig(games=2, families='garden:16'), 2)
    _, _, bt = label_round(None, episodes, 0.0, 1, 0, teacher='warnsdorff-bt')
    _, _, turn_order = label_round(None, episodes, 0.0, 1, 0, teacher='warnsdorff-learned',
                                   tie_rule=str(rule))
    _, _, shipped = label_round(None, episodes, 0.0, 1, 0, teacher='warnsdorff-learned')
    assert np.array_equal(np.nan_to_num(bt), np.nan_to_num(turn_order))
    assert not np.array_equal(np.nan_to_num(bt), np.nan_to_num(shipped))


def test_a_rule_per_family_teaches_the_maps_of_that_family_and_the_shipped_rule_the_rest(tmp_path):
    rule = tmp_path / 'turn_order.json'
    save_rule(rule, warnsdorff_order())
    garden, rooms = round_episodes(ScaleConfig(games=2, families='garden:16,rooms:16'), 2)
    for episode, taught_by_turn_order in ((garden, True), (rooms, False)):
        _, _, bt = label_round(None, [episode], 0.0, 1, 0, teacher='warnsdorff-bt')
        _, _, per_family = label_round(None, [episode], 0.0, 1, 0, teacher='warnsdorff-learned',
                                       tie_rule=f'garden={rule}')
        same = np.array_equal(np.nan_to_num(bt), np.nan_to_num(per_family))
        assert same == taught_by_turn_order, episode.map_id


def test_a_rule_spec_names_a_file_per_family_and_refuses_two_for_the_rest():
    assert rule_for('rooms=a.json,b.json', 'rooms40-21-0') == 'a.json'
    assert rule_for('rooms=a.json,b.json', 'garden32-1000-3') == 'b.json'
    assert rule_for('rooms=a.json', 'field48-1000-0') == ''  # the shipped rule
    with pytest.raises(ValueError, match='at most one FILE'):
        rule_for('a.json,b.json', 'rooms40-21-0')


def test_a_teacher_spec_names_a_planner_per_family_then_per_size():
    spec = 'rooms=known-tour,indoor=known-tour,warnsdorff-rollout@10,warnsdorff-learned'
    assert teacher_for(spec, (40, 40), 'rooms40-21-0') == 'known-tour'
    assert teacher_for(spec, (10, 10), 'thesis-7-3') == 'warnsdorff-rollout'
    assert teacher_for(spec, (32, 32), 'garden32-1000-3') == 'warnsdorff-learned'
    assert teacher_for('warnsdorff-bt', (64, 64), 'indoor64-1-0') == 'warnsdorff-bt'
    with pytest.raises(ValueError, match='no KIND= names'):
        teacher_for('rooms=known-tour', (32, 32), 'garden32-1000-3')


def test_a_log_begun_by_an_older_version_keeps_its_columns_when_a_run_resumes(tmp_path):
    log = tmp_path / 'rounds.csv'
    append_row(log, {'round': 0, 'loss': 0.5})
    append_row(log, {'round': 1, 'loss': 0.25, 'unseen_agreement': 0.97})
    with open(log) as stream:
        rows = list(csv.DictReader(stream))
    assert rows == [{'round': '0', 'loss': '0.5'}, {'round': '1', 'loss': '0.25'}]


REGRET_RUN = ['--run-name', 'regret', '--games', '2', '--families', 'thesis:10', '--rounds', '1',
              '--eval-maps', '1', '--eval-size', '16', '--epochs', '2',
              '--teacher', 'warnsdorff-learned',
              '--regret-families', 'garden:12', '--regret-sample', '100', '--regret-epochs', '1']


@pytest.fixture(scope='module')
def dagger_run(tmp_path_factory):
    """Return the folder of a run of one DAgger round and no regret round yet."""
    runs = tmp_path_factory.mktemp('runs')
    assert main(REGRET_RUN + ['--runs', str(runs)]) == 0
    return runs / 'regret'


def test_regret_rounds_follow_the_dagger_rounds_resume_and_export_the_last(dagger_run, tmp_path):
    shutil.copytree(dagger_run, tmp_path / 'regret')
    assert main(REGRET_RUN + ['--runs', str(tmp_path), '--regret-games', '1']) == 0
    run = tmp_path / 'regret'
    first = (run / 'regret-0.npz').stat().st_mtime_ns
    assert main(REGRET_RUN + ['--runs', str(tmp_path), '--regret-games', '1,1']) == 0
    assert (run / 'regret-0.npz').stat().st_mtime_ns == first  # round 0 was not labelled again
    with open(run / 'regret_rounds.csv') as stream:
        rows = list(csv.DictReader(stream))
    assert [int(row['regret_round']) for row in rows] == [0, 1]
    assert all(int(row['departures']) > 0 for row in rows)
    assert int(rows[1]['labels']) == 100 + 2 * (int(rows[0]['departures'])
                                                + int(rows[1]['departures']))
    _, spec, sidecar = load_policy(run / 'policy.pt')
    assert spec.version == 3 and sidecar['regret_round'] == 1 and sidecar['fine_tunes_round'] == 0
    # Every departure scores two moves, the driver's and the teacher's, by minus the moves to
    # finish; the other legal moves score alike, below both; blocked moves are not labelled.
    _, _, scores = load_labels(run / 'regret-0.npz')
    for row in scores:
        legal = np.sort(row[~np.isnan(row)])[::-1]
        assert len(legal) >= 2 and legal[0] < 0
        assert (legal[2:] == legal[-1]).all() and (legal[2:] <= min(WORSE, legal[1] - 1)).all()


def test_a_regret_round_at_a_lower_rate_moves_the_network_less_from_the_round_it_tunes(
        dagger_run, tmp_path):
    moved = {}
    for name, extra in (('full', []), ('fifth', ['--regret-learning-rate', '6e-5'])):
        shutil.copytree(dagger_run, tmp_path / name / 'regret')
        assert main(REGRET_RUN + ['--runs', str(tmp_path / name), '--regret-games', '1']
                    + extra) == 0
        start = torch.load(tmp_path / name / 'regret' / 'network-0.pt')
        tuned = torch.load(tmp_path / name / 'regret' / 'regret-network-0.pt')
        moved[name] = sum(float((tuned[key] - start[key]).norm() ** 2) for key in start) ** 0.5
    assert 0 < moved['fifth'] < moved['full'] / 2, moved
    with pytest.raises(SystemExit, match='regret-learning-rate'):
        main(REGRET_RUN + ['--runs', str(tmp_path), '--regret-learning-rate', '-1'])


def test_an_interrupted_regret_round_labels_only_the_shares_it_lacks(dagger_run, tmp_path):
    config = ScaleConfig(games=2, families='thesis:10', teacher='warnsdorff-learned',
                         regret_families='garden:12', regret_games='3')
    driver = dagger_run / 'policy-0.pt'
    everything = label_departures(config, tmp_path, 0, driver)
    first_share = departure_labels(str(driver), 'warnsdorff-learned',
                                   shares_of(regret_episodes(config, 0))[0])
    assert first_share is not None and 0 < len(first_share[0]) < len(everything[0])
    # A run stopped after its first share, which (say) found no departure: the round labels
    # the rest and keeps what the share held.
    resumed_dir = tmp_path / 'resumed'
    (resumed_dir / 'regret-0-shares').mkdir(parents=True)
    np.savez(resumed_dir / 'regret-0-shares' / '00.npz', empty=True)
    resumed = label_departures(config, resumed_dir, 0, driver)
    skipped = len(first_share[0])
    for kept, full in zip(resumed, everything):
        assert np.array_equal(kept, full[skipped:], equal_nan=True)
    assert not (resumed_dir / 'regret-0-shares').exists()


def test_a_v4_drivers_departures_carry_its_own_tour_move_and_a_share_labels_some_of_them():
    from ccpp_planner.dqn.observation import EgocentricFeatures
    from ccpp_planner.game.maps import parse_map_spec
    from ccpp_planner.policies.dqn import default_model
    v4 = str(default_model().parent / 'ccpp_v4_late.pt')
    episodes = list(parse_map_spec('garden:2:40:12'))
    every = departure_labels(v4, 'warnsdorff-bt', episodes)
    assert every is not None and every[1].shape[1] == 34  # v4 features, not v3's 30
    # The state's tour move is the driver's own planner's: one move, in every departure.
    assert (every[1][:, EgocentricFeatures.TOUR_FIRST_MOVE].sum(axis=1) == 1).all()
    some = departure_labels(v4, 'warnsdorff-bt', episodes, keep=0.4)
    assert some is not None and 0 < len(some[0]) < len(every[0])
    # The driver plays the same game whatever is labelled: the share's rows are rows of all.
    rows = {(p.tobytes(), f.tobytes(), s.tobytes()) for p, f, s in zip(*every[:3])}
    assert all((p.tobytes(), f.tobytes(), s.tobytes()) in rows for p, f, s in zip(*some[:3]))


def test_regret_rounds_refuse_a_share_of_departures_outside_zero_to_one(tmp_path):
    with pytest.raises(SystemExit, match='regret-keep'):
        main(['--run-name', 'r', '--regret-games', '2', '--regret-keep', '0',
              '--runs', str(tmp_path)])


def test_regret_rounds_refuse_a_teacher_that_cannot_play_on(tmp_path):
    with pytest.raises(SystemExit, match='registered planner'):
        main(['--run-name', 'r', '--teacher', 'privileged-rollout', '--regret-games', '2',
              '--runs', str(tmp_path)])


def test_each_regret_round_plays_its_own_families_and_the_last_list_the_rest():
    config = ScaleConfig(regret_games='2,2,2', regret_families='garden:12;indoor:24,rooms:20')
    shapes = [[e.obstacles.shape for e in regret_episodes(config, k)] for k in range(3)]
    assert shapes == [[(12, 12)] * 2, [(24, 24), (20, 20)], [(24, 24), (20, 20)]]
    assert [e.map_id for e in regret_episodes(config, 1)] != [
        e.map_id for e in regret_episodes(config, 2)]
    with pytest.raises(SystemExit, match='no family'):
        regret_episodes(ScaleConfig(regret_games='2', regret_families=';'), 0)


def test_a_v4_run_warm_started_from_v3_begins_as_v3_and_learns_the_tour_move(tmp_path):
    from ccpp_planner.dqn.observation import EgocentricFeatures
    from ccpp_planner.policies.dqn import default_model
    v3 = default_model().parent / 'ccpp_v3_scale.pt'
    assert main(['--run-name', 'warm', '--runs', str(tmp_path), '--rounds', '2', '--games', '2',
                 '--families', 'rooms:12', '--eval-maps', '1', '--eval-size', '16',
                 '--epochs', '1',
                 '--observation', '4', '--warm-start', 'ccpp_v3_scale.pt',
                 '--teacher', 'known-tour']) == 0
    run = tmp_path / 'warm'
    # Round 0 is v3 itself: the tour move it cannot read has zero weight.
    v3_module, v3_spec, _ = load_policy(v3)
    _, spec, sidecar = load_policy(run / 'policy.pt')
    assert (spec.version, spec.features) == (4, 34) and sidecar['round'] == 1
    network = make_network(spec)
    network.load_state_dict(torch.load(run / 'network-0.pt'))
    planes = torch.rand(8, spec.planes, spec.height, spec.width) * 255
    features = torch.rand(8, spec.features)
    with torch.no_grad():
        assert torch.allclose(network.eval()(planes, features),
                              v3_module(planes, features[:, :v3_spec.features]), atol=1e-5)
    with open(run / 'rounds.csv') as stream:
        assert [int(row['round']) for row in csv.DictReader(stream)] == [1]
    # Round 1's labels: known-tour teaches, and its move is the one its feature shows.
    _, features, scores = load_labels(run / 'labels-1.npz')
    tour = features[:, EgocentricFeatures.TOUR_FIRST_MOVE]
    assert len(scores) > 50 and (tour.sum(axis=1) == 1).all()
    assert (scores == 1.0).sum(axis=1).tolist() == [1] * len(scores)
    assert (np.argmax(scores == 1.0, axis=1) == np.argmax(tour, axis=1)).all()


def test_a_warm_start_from_a_file_of_another_layout_is_refused(tmp_path):
    from ccpp_planner.policies.dqn import default_model
    with pytest.raises(SystemExit, match='does not extend'):
        main(['--run-name', 'bad', '--runs', str(tmp_path), '--rounds', '1',
              '--warm-start', str(default_model().parent / 'ccpp_dqn.pt'), '--observation', '4'])
