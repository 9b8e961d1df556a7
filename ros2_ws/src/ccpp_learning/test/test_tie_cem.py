"""ccpp-train-ties: the cross-entropy search for warnsdorff-learned's tie rule."""

import csv
import json

import numpy as np

from ccpp_learning.tie_cem import (EVERY_MOVE_ONWARD, family_specs, main, moves_per_cell, noise,
                                   searched_features)
from ccpp_planner.policies.tie_rule import load_rule, save_rule, TIE_FEATURES, warnsdorff_order
from ccpp_planner.policies.tour import warnsdorff_tour_rule


def test_every_generation_plays_fresh_maps_of_every_family_and_validation_is_fixed():
    families = 'garden:16,rooms:20'
    first, second = family_specs(families, 5000, 2), family_specs(families, 5001, 2)
    assert [spec.split(':')[0] for spec in first] == ['garden'] * 2 + ['rooms'] * 2
    assert not set(first) & set(second)
    assert family_specs(families, 500, 2) == family_specs(families, 500, 2)
    # The starting rule is warnsdorff-bt: the same moves on the same game.
    assert moves_per_cell(warnsdorff_order(), first[0]) == moves_per_cell(None, first[0])


def test_a_run_resumes_after_its_last_generation_and_exports_a_loadable_rule(tmp_path):
    common = ['--run-name', 'tiny', '--population', '3', '--games', '1', '--validation-games', '1',
              '--families', 'garden:12', '--fixed', 'map_down,map_left,map_right',
              '--runs', str(tmp_path)]
    assert main(common + ['--generations', '1']) == 0
    assert main(common + ['--generations', '2']) == 0
    with open(tmp_path / 'tiny' / 'generations.csv') as stream:
        rows = list(csv.DictReader(stream))
    assert [int(row['generation']) for row in rows] == [0, 1]
    assert all(float(row['best_ratio']) <= float(row['mean_ratio']) for row in rows)
    rule = load_rule(tmp_path / 'tiny' / 'rule.json').weights
    fixed = [TIE_FEATURES.index(name) for name in ('map_down', 'map_left', 'map_right')]
    assert np.all(rule[fixed] == 0)  # the fixed features kept their starting weight
    later = [TIE_FEATURES.index(name) for name in ('onward', 'left_behind')]
    assert np.all(rule[later] == 0)  # by default only the first rule's features are searched
    about = json.loads((tmp_path / 'tiny' / 'rule.json').read_text())
    assert about['trained_by'] == 'ccpp-train-ties'


def test_a_run_of_every_move_starts_from_a_given_rule_and_exports_a_rule_of_every_move(tmp_path):
    start = tmp_path / 'start.json'
    save_rule(start, warnsdorff_order(), {'trained_by': 'test'})
    assert main(['--run-name', 'moves', '--population', '3', '--games', '1',
                 '--validation-games', '1', '--families', 'garden:12', '--generations', '1',
                 '--settles', 'every-move', '--start', str(start), '--spread', '0.01',
                 '--runs', str(tmp_path)]) == 0
    rule = load_rule(tmp_path / 'moves' / 'rule.json')
    assert rule.settles == 'every-move'
    # The start has no degree weight; a rule of every move starts with Warnsdorff's rule first.
    assert abs(rule.weights[TIE_FEATURES.index('onward')] - EVERY_MOVE_ONWARD) < 0.2
    assert np.allclose(rule.weights[:3], warnsdorff_order()[:3], atol=0.2)


def test_only_the_searched_features_draw_so_a_run_of_the_first_rule_replays_exactly():
    first = searched_features('first')
    assert first.sum() == 17 and not first[TIE_FEATURES.index('left_behind')]
    every = searched_features('all')  # all but tour_first, which warnsdorff-bt's ties lack
    assert every.sum() == len(TIE_FEATURES) - 1 and not every[TIE_FEATURES.index('tour_first')]
    assert searched_features('first,left_behind').sum() == 18
    draw = noise(np.random.default_rng([5, 0]), first)
    assert np.array_equal(draw[first], np.random.default_rng([5, 0]).standard_normal(17))
    assert np.all(draw[~first] == 0)


def test_a_run_for_known_tour_ties_starts_from_its_moves_and_scores_against_it(tmp_path):
    spec = family_specs('rooms:12', 6000, 1)[0]
    assert moves_per_cell(warnsdorff_tour_rule(), spec, planner='known-tour-ties') == (
        moves_per_cell(None, spec, planner='known-tour-ties'))
    assert main(['--run-name', 'tour', '--population', '2', '--games', '1',
                 '--validation-games', '1', '--families', 'rooms:12', '--generations', '1',
                 '--planner', 'known-tour-ties', '--features', 'onward,tour_first,cut_off',
                 '--runs', str(tmp_path)]) == 0
    with open(tmp_path / 'tour' / 'generations.csv') as stream:
        (row,) = list(csv.DictReader(stream))
    assert float(row['known_tour_ties_moves_per_cell']) > 1.0
    about = json.loads((tmp_path / 'tour' / 'rule.json').read_text())
    assert about['planner'] == 'known-tour-ties' and 'validation_ratio_to_known_tour_ties' in about
    weights = load_rule(tmp_path / 'tour' / 'rule.json').weights
    searched = [TIE_FEATURES.index(name) for name in ('onward', 'tour_first', 'cut_off')]
    assert np.all(np.delete(weights, searched) == 0)
