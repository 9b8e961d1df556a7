"""The DQN policies: safety layer, batched decisions, rollout over the network, shipped models."""

import numpy as np
import pytest

from ccpp_planner.game.coverage_game import replay_path
from ccpp_planner.game.maps import thesis_episodes
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy


def test_safety_layer_replans_when_the_robot_is_moved_off_its_escape_route():
    # The planner node's own safety layer may override a move (an obstacle appeared on the
    # route); the next decision must start from where the robot is, not from the stale route.
    agent = make_policy('dqn+safety')
    known = np.full((6, 6), 3, dtype=np.uint8)  # all visited ...
    known[5, 5] = 1                            # ... but one far cell
    agent.reset(known, (0, 0), 100)
    for _ in range(agent.patience + 1):        # no new cell: the escape takes over
        action = agent.act(known, (0, 0), 100)
    assert agent.route, 'the escape planned a route'
    assert agent.route[0] in ((0, 1), (1, 0))
    moved_to = (2, 2)                          # somewhere off the route
    action = agent.act(known, moved_to, 99)
    assert agent.route == [], 'the route from (0, 0) no longer starts next to the robot'
    assert not blocked_moves(known, moved_to)[action]
    known[5, 5] = 2                            # the target turns out an obstacle
    for budget in (98, 97, 96, 95, 94):
        action = agent.act(known, moved_to, budget)
        assert not blocked_moves(known, moved_to)[action], 'nothing left: still no bump'
        assert agent.route == []


def test_batched_decisions_are_the_decisions_made_one_game_at_a_time():
    # Rollouts decide four simulated games with one forward pass; that must change nothing.
    rng = np.random.default_rng(31)
    episodes = thesis_episodes(8, seed=31)
    known = np.stack([np.where(e.obstacles, 2, 1).astype(np.uint8) for e in episodes])
    known[(known == 1) & (rng.random(known.shape) < 0.5)] = 3   # half the free cells visited
    robots = np.array([e.start for e in episodes])
    known[np.arange(8), robots[:, 0], robots[:, 1]] = 3
    budgets = rng.integers(5, 120, size=8)
    first = make_policy('dqn+safety')
    alone = [first.clone() for _ in episodes]
    together = [first.clone() for _ in episodes]
    for policies in (alone, together):
        for i, policy in enumerate(policies):
            policy.reset(known[i], tuple(robots[i]), int(budgets[i]))
    expected = [policy.act(known[i], tuple(robots[i]), int(budgets[i]))
                for i, policy in enumerate(alone)]
    got = type(first).act_together(together, known, robots, budgets)
    assert got.tolist() == expected
    assert len(set(expected)) > 1, 'the six states should not all ask for the same move'


@pytest.mark.slow
def test_rollout_over_the_network_covers_every_reachable_cell_without_a_bump():
    policy = make_policy('dqn-rollout')
    for episode in thesis_episodes(3, seed=2):
        episode.budget = 10 * episode.reachable.sum()
        result = play_episode(policy, episode)
        assert result.complete and replay_path(episode, result.path)['bumps'] == 0


@pytest.mark.parametrize('name', ['ccpp_dqn.pt', 'ccpp_dqn_dqfd.pt'])
def test_both_shipped_ccpp_models_load_and_cover_held_out_games_without_a_bump(name):
    from ccpp_planner.policies.dqn import default_model
    model = default_model().parent / name
    assert model.stat().st_size < 5_000_000
    agent = make_policy('dqn+safety', model=model)
    results = [play_episode(agent, episode) for episode in thesis_episodes(10, seed=7)]
    assert all(result.bumps == 0 for result in results)
    assert np.mean([result.coverage for result in results]) > 0.95


def test_the_robot_scale_model_alone_covers_held_out_gardens_without_a_bump():
    from ccpp_planner.dqn.observation import MultiScaleObservation
    from ccpp_planner.game.maps import garden_episodes
    from ccpp_planner.policies.dqn import default_model
    model = default_model().parent / 'ccpp_v3_scale.pt'
    assert model.stat().st_size < 5_000_000
    network_alone = make_policy('dqn', model=model)
    assert isinstance(network_alone.observation, MultiScaleObservation)
    results = [play_episode(network_alone, e) for e in garden_episodes(3, seed=11, size=24)]
    assert all(result.bumps == 0 for result in results)
    assert np.mean([result.coverage for result in results]) > 0.95


def test_the_shipped_set_plays_the_window_network_on_small_areas_and_the_multi_scale_one_above():
    from ccpp_planner.dqn.observation import MultiScaleObservation
    from ccpp_planner.policies.dqn import default_model, model_set
    planner = make_policy('dqn+safety')
    for side, multi_scale in ((10, False), (17, False), (18, True), (64, True)):
        planner.reset(np.zeros((side, 12), dtype=np.uint8), (0, 0), 100)
        assert isinstance(planner.observation, MultiScaleObservation) == multi_scale, side
    shipped = default_model().parent
    assert model_set('ccpp_dqn.pt@19,ccpp_v3_scale.pt') == [
        (19, shipped / 'ccpp_dqn.pt'), (None, shipped / 'ccpp_v3_scale.pt')]
    with pytest.raises(ValueError, match='the last model must take any size'):
        model_set('ccpp_dqn.pt@19')


def test_warnsdorffs_moves_are_the_unvisited_neighbours_with_the_fewest_onward_cells():
    from ccpp_planner.policies.dqn import not_fewest_onward
    known = np.full((5, 5), 3, dtype=np.uint8)    # all visited
    robot = (2, 2)
    known[1, 2] = known[0, 2] = 1                 # up: one onward cell, (0, 2)
    known[3, 2] = known[4, 2] = known[3, 1] = 1   # down: onward cells (4, 2) and (3, 1): 2
    assert not_fewest_onward(known, robot).tolist() == [False, True, True, True]
    known[2, 1] = 1                               # left: onward (3, 1): 1, tied with up
    assert not_fewest_onward(known, robot).tolist() == [False, True, False, True]
    known[:] = 3                                  # no unvisited neighbour: no rule
    assert not not_fewest_onward(known, robot).any()


def test_a_set_part_marked_warnsdorff_chooses_among_warnsdorffs_moves_only_behind_safety():
    from ccpp_planner.policies.dqn import DqnPolicy, fewest_first_networks, model_set
    spec = 'ccpp_dqn.pt@17,ccpp_v3_scale.pt+warnsdorff'
    assert [path.name for path in fewest_first_networks(spec)] == ['ccpp_v3_scale.pt']
    assert [path.name for _, path in model_set(spec)] == ['ccpp_dqn.pt', 'ccpp_v3_scale.pt']
    known = np.full((24, 24), 3, dtype=np.uint8)
    robot = (12, 12)
    known[11, 12] = known[10, 12] = 1             # up: one onward cell
    known[13, 12] = known[14, 12] = known[13, 11] = 1  # down: two
    q = np.array([0.0, 1.0, -1.0, -1.0])          # the network would go down
    marked, plain = DqnPolicy(spec, safety=True), DqnPolicy(spec.split('+')[0], safety=True)
    for policy in (marked, plain):
        policy.reset(known, robot, 100)
    assert marked.decide(q, known, robot) == 0    # up: the rule's move
    assert plain.decide(q, known, robot) == 1     # down: the network's
    small = np.full((10, 10), 3, dtype=np.uint8)  # v2 plays below 18 cells: not marked
    small[4, 5] = small[3, 5] = 1
    small[6, 5] = small[7, 5] = small[6, 4] = 1
    marked.reset(small, (5, 5), 100)
    assert marked.decide(q, small, (5, 5)) == 1
    alone = DqnPolicy(spec, safety=False)         # the network alone: its own argmax
    alone.reset(known, robot, 100)
    assert alone.decide(q, known, robot) == 1


@pytest.mark.parametrize('name', ['ccpp_dqn.pt', 'ccpp_v3_scale.pt'])
def test_a_shipped_models_weights_read_back_give_its_q_values_to_train_on(name, tmp_path):
    import torch
    from ccpp_planner.dqn.networks import make_network
    from ccpp_planner.dqn.policy_file import (export_policy, load_policy, policy_members,
                                              policy_weights)
    from ccpp_planner.policies.dqn import model_set

    path = model_set(name)[-1][1]
    shipped, spec, _ = load_policy(path)
    network = make_network(spec, policy_members(path))
    weights = policy_weights(path, network)
    assert set(weights) == set(network.state_dict())
    # Exported again, the weights make the same policy file, Q-value for Q-value.
    again, _, _ = load_policy(export_policy(network, spec, tmp_path / 'again.pt'))
    planes = torch.rand(16, spec.planes, spec.height, spec.width) * 255
    features = torch.rand(16, spec.features)
    assert torch.allclose(again(planes, features), shipped(planes, features), atol=1e-5)


@pytest.mark.parametrize('name', ['ccpp_dqn.pt', 'ccpp_v3_scale.pt', 'ccpp_v4_late.pt'])
def test_the_shipped_perceptrons_decide_in_numpy_with_their_files_q_values(name):
    import torch
    from ccpp_planner.dqn.networks import NumpyQNetwork
    from ccpp_planner.dqn.policy_file import decision_forward, load_policy
    from ccpp_planner.policies.dqn import model_set

    path = model_set(name)[-1][1]
    scripted, spec, _ = load_policy(path)
    forward = decision_forward(path)
    assert isinstance(forward, NumpyQNetwork)
    rng = np.random.default_rng(11)
    planes = rng.integers(0, 256, (32, spec.planes, spec.height, spec.width), dtype=np.uint8)
    features = rng.random((32, spec.features), dtype=np.float32) * 4
    with torch.no_grad():
        expected = scripted(torch.from_numpy(planes).float(), torch.from_numpy(features)).numpy()
    q = forward(planes, features)
    assert q.shape == (32, 4) and q.dtype == np.float32
    assert np.allclose(q, expected, atol=1e-4)
    assert (q.argmax(axis=1) == expected.argmax(axis=1)).all()
    # One observation at a time, as the node decides, gives the same rows.
    assert np.allclose(forward(planes[:1], features[:1]), q[:1], atol=1e-6)


def test_a_dqn_policy_decides_on_one_blas_thread():
    from threadpoolctl import threadpool_info

    make_policy('dqn+safety')
    blas = [pool for pool in threadpool_info() if pool['user_api'] == 'blas']
    assert blas and all(pool['num_threads'] == 1 for pool in blas)


def test_an_ensemble_and_the_thesis_network_decide_as_torchscript(tmp_path):
    import torch
    from ccpp_planner.dqn.networks import make_network, NumpyQNetwork
    from ccpp_planner.dqn.observation import MultiScaleObservation
    from ccpp_planner.dqn.policy_file import decision_forward, export_policy
    from ccpp_planner.policies.dqn import model_set

    spec = MultiScaleObservation().spec
    torch.manual_seed(4)
    ensemble = export_policy(make_network(spec, 2), spec, tmp_path / 'two.pt')
    for path in (ensemble, model_set('thesis_dqn.pt')[-1][1]):
        assert not isinstance(decision_forward(path), NumpyQNetwork)


def test_an_ensemble_plays_the_mean_q_values_of_its_members_and_reads_back_member_by_member(
        tmp_path):
    import torch
    from ccpp_planner.dqn.networks import make_network
    from ccpp_planner.dqn.observation import MultiScaleObservation
    from ccpp_planner.dqn.policy_file import (export_policy, load_policy, policy_members,
                                              policy_weights, PolicyFileError)

    spec = MultiScaleObservation().spec
    torch.manual_seed(3)
    ensemble = make_network(spec, 3)
    path = export_policy(ensemble, spec, tmp_path / 'three.pt')
    frozen, _, _ = load_policy(path)
    planes = torch.rand(16, spec.planes, spec.height, spec.width) * 255
    features = torch.rand(16, spec.features)
    with torch.no_grad():
        mean = sum(member.eval()(planes, features) for member in ensemble.members) / 3
        assert torch.allclose(frozen(planes, features), mean, atol=1e-5)
    assert policy_members(path) == 3
    again = make_network(spec, policy_members(path))
    again.load_state_dict(policy_weights(path, again))
    for member, read in zip(ensemble.members, again.members):
        pairs = zip(member.state_dict().values(), read.state_dict().values())
        assert all(torch.equal(a, b) for a, b in pairs)
    with pytest.raises(PolicyFileError, match='do not give its Q-values'):
        policy_weights(path, make_network(spec))  # one network cannot hold three
    # The planner runs an ensemble file as it runs one network (untrained here, so only: no
    # bump, and the whole budget played).
    result = play_episode(make_policy('dqn+safety', model=path),
                          next(iter(thesis_episodes(1, seed=5))))
    assert result.bumps == 0 and result.moves == result.budget


def test_a_v4_network_plans_its_tour_ahead_on_a_worker_with_the_same_moves():
    # The v4 network's tour feature is planned one decision late, so the node's worker can plan
    # it while the robot drives. The shipped set plans ahead only where its floor player
    # (known-tour) can play: above 17 cells a side.
    from ccpp_planner.game.maps import parse_map_spec
    from ccpp_planner.runtime.plan_worker import start_plan_worker
    shipped = make_policy('dqn+safety')
    assert shipped.plans_ahead and shipped.plans_ahead_on((18, 10))
    assert not shipped.plans_ahead_on((17, 17))
    assert not make_policy('dqn+safety', model='ccpp_dqn.pt@17,ccpp_v3_scale.pt').plans_ahead
    episode = next(iter(parse_map_spec('rooms:1:6:16')))
    alone = play_episode(make_policy('dqn+safety', model='ccpp_v4_tour.pt'), episode)
    worker = start_plan_worker()
    try:
        policy = make_policy('dqn+safety', model='ccpp_v4_tour.pt')
        assert policy.plans_ahead
        ahead = play_episode(policy, episode, plan_worker=worker)
    finally:
        worker.shutdown()
    assert alone.complete and ahead.path == alone.path
