"""ccpp-train-gate: a gate that picks v3 on lawns and the v4 network on floors, in one file."""

import functools

import numpy as np
import pytest
import torch

from ccpp_learning.gate import accuracy, family_games, frozen, gated_pair, make_gate, train_gate
from ccpp_planner.dqn.observation import EgocentricFeatures, GatedObservation
from ccpp_planner.dqn.policy_file import export_policy, load_policy
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.dqn import model_set
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy


def observations(count: int, seed: int):
    generator = torch.Generator().manual_seed(seed)
    spec = GatedObservation().spec
    planes = torch.randint(0, 256, (count, spec.planes, spec.height, spec.width),
                           generator=generator).float()
    return planes, torch.rand(count, spec.features, generator=generator)


def gated(bias: float):
    lawn, _ = frozen('ccpp_v3_scale.pt')
    floor, _ = frozen('ccpp_v4_tour.pt')
    gate = make_gate(8)
    torch.nn.init.zeros_(gate[-1].weight)
    torch.nn.init.constant_(gate[-1].bias, bias)
    return gated_pair(lawn, floor, gate), lawn, floor


def test_a_gate_sure_of_a_lawn_gives_v3s_q_values_and_sure_of_a_floor_the_v4_networks():
    planes, features = observations(16, 0)
    lawn_sure, lawn, floor = gated(40.0)
    floor_sure, _, _ = gated(-40.0)
    with torch.no_grad():
        v3 = lawn(planes, features[:, :EgocentricFeatures.COUNT])
        v4 = floor(planes, features[:, :EgocentricFeatures.TOUR_COUNT])
        assert torch.allclose(lawn_sure(planes, features), v3, atol=1e-5)
        assert torch.allclose(floor_sure(planes, features), v4, atol=1e-5)
        assert not torch.allclose(v3, v4, atol=1e-2)
        even, _, _ = gated(0.0)
        assert torch.allclose(even(planes, features), 0.5 * (v3 + v4), atol=1e-5)


def test_the_gated_file_loads_as_a_v5_policy_that_plans_ahead(tmp_path):
    network, _, _ = gated(0.0)
    path = export_policy(network, GatedObservation().spec, tmp_path / 'gated.pt')
    _, spec, _ = load_policy(path)
    assert (spec.version, spec.features) == (5, EgocentricFeatures.GATED_COUNT)
    policy = make_policy('dqn+safety', model=path)
    assert policy.plans_ahead


def test_the_gate_learns_to_tell_two_kinds_of_map_apart_with_the_classes_weighted_alike():
    # Lawn states have few thin walls, floor states many: a gate must learn it even when one
    # class has four times the states of the other.
    rng = np.random.default_rng(0)
    lawn_count, floor_count = 800, 200
    statistics = rng.random((lawn_count + floor_count, 3)).astype(np.float32) * 0.4
    statistics[lawn_count:, 1] += 0.6
    lawn = np.r_[np.ones(lawn_count), np.zeros(floor_count)].astype(np.float32)
    torch.manual_seed(0)
    gate = make_gate(8)
    losses = train_gate(gate, (statistics, lawn), epochs=30, learning_rate=3e-3)
    assert losses[-1] < losses[0]
    lawn_right, floor_right = accuracy(gate, (statistics, lawn))
    assert lawn_right > 0.95 and floor_right > 0.95


def test_the_gates_games_are_drawn_from_its_own_seeds_one_a_family_lawns_first():
    games = family_games('garden:32,rooms:40', 3, 3000)
    assert [lawn for lawn, _ in games] == [1, 1, 1, 0, 0, 0]
    seeds = {int(episode.map_id.split('-')[1]) for _, episode in games}
    assert seeds == {3000, 3001}


GAME = 'garden:1:3000:14'


@functools.lru_cache(maxsize=None)
def expert_alone(expert: str):
    """Return the expert's own dqn+safety game (played once for all the cases that need it)."""
    episode = next(iter(parse_map_spec(GAME)))
    return play_episode(make_policy('dqn+safety', model=model_set(expert)[-1][1]), episode)


@pytest.mark.slow
@pytest.mark.parametrize('bias, prior, rule, expert', [
    (40.0, 0.0, 'sum', 'ccpp_v3_scale.pt'),
    # a prior no game's states outweigh: the floor expert
    (40.0, -1e9, 'sum', 'ccpp_v4_tour.pt'),
    # the sum begins at -2 and gains 1 a state: the floor expert plays the first two and holds
    (1.0, -2.0, 'floor-holds', 'ccpp_v4_tour.pt')])
def test_a_gated_pair_plays_the_whole_game_as_the_expert_its_gate_prior_and_rule_pick(
        tmp_path, bias, prior, rule, expert):
    network, _, _ = gated(bias)
    path = export_policy(network, GatedObservation().spec, tmp_path / 'gated.pt',
                         {'gate_prior': prior, 'gate_rule': rule})
    pair = make_policy('dqn+safety', model=path)
    played = play_episode(pair, next(iter(parse_map_spec(GAME))))
    assert pair.lawn_expert == (expert == 'ccpp_v3_scale.pt')
    assert played.path == expert_alone(expert).path and played.moves > 100
