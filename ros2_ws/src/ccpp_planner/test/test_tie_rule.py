"""warnsdorff-learned: warnsdorff-bt whose ties a learned linear rule settles."""

import json

import numpy as np
import pytest

from ccpp_planner.game.coverage_game import replay_path
from ccpp_planner.game.grid import DOWN, FREE, LEFT, OBSTACLE, RIGHT, UNKNOWN, UP, VISITED
from ccpp_planner.game.maps import garden_episodes, generated_episodes
from ccpp_planner.policies.base import shipped_file
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import LEARNED_POLICIES, make_policy, takes_model
from ccpp_planner.policies.tie_rule import (LearnedTiesPlanner, load_rule, save_rule, SHIPPED_RULE,
                                            TIE_FEATURES, tie_features, TieRuleError,
                                            warnsdorff_order)


def feature(values, name):
    return values[TIE_FEATURES.index(name)]


def test_the_turn_order_alone_is_warnsdorff_bt_move_for_move():
    for episode in garden_episodes(2, seed=21, size=20):
        bt = play_episode(make_policy('warnsdorff-bt'), episode)
        rule = play_episode(LearnedTiesPlanner(weights=warnsdorff_order()), episode)
        assert rule.path == bt.path


def test_a_rule_of_every_move_whose_degree_weight_dominates_is_warnsdorff_bt():
    weights = warnsdorff_order()
    weights[TIE_FEATURES.index('onward')] = -100.0  # Warnsdorff's rule first, the turn order next
    for episode in garden_episodes(2, seed=21, size=20):
        bt = play_episode(make_policy('warnsdorff-bt'), episode)
        rule = play_episode(LearnedTiesPlanner(weights=weights, settles='every-move'), episode)
        assert rule.path == bt.path


def test_a_rule_of_every_move_may_step_onto_a_neighbour_with_more_onward_cells():
    # Facing right at (1, 1): right, (1, 2), has 2 onward cells; down, (2, 1), has 1. Warnsdorff
    # steps down; a rule that weighs the open ray ahead above the degree goes right.
    known = np.full((4, 5), FREE, dtype=np.uint8)
    known[0, :] = OBSTACLE
    known[1, 0] = known[2, 0] = known[3, :2] = OBSTACLE
    known[1, 1] = VISITED
    weights = np.zeros(len(TIE_FEATURES))
    weights[TIE_FEATURES.index('onward')], weights[TIE_FEATURES.index('ray')] = -1.0, 20.0
    bt = make_policy('warnsdorff-bt')
    bt.reset(known, (1, 1), 50)
    bt.heading = RIGHT
    assert bt.act(known, (1, 1), 50) == DOWN
    rule = LearnedTiesPlanner(weights=weights, settles='every-move')
    rule.reset(known, (1, 1), 50)
    rule.heading = RIGHT
    assert rule.act(known, (1, 1), 50) == RIGHT


def test_the_shipped_rule_covers_every_reachable_cell_of_each_family_without_a_bump():
    assert 'warnsdorff-learned' in LEARNED_POLICIES and not takes_model('warnsdorff-learned')
    for kind, size in (('garden', 24), ('rooms', 24), ('field', 24)):
        for episode in generated_episodes(kind, 2, seed=21, size=size):
            result = play_episode(make_policy('warnsdorff-learned'), episode)
            assert result.complete and result.bumps == 0, f'{kind}: {episode.map_id}'
            derived = replay_path(episode, result.path)
            assert derived['moves'] == result.moves and derived['bumps'] == 0


def test_the_shipped_rule_departs_from_warnsdorff_bt_only_at_its_ties():
    policy = make_policy('warnsdorff-learned')
    assert not np.allclose(policy.weights, warnsdorff_order())  # it learned something
    episode = garden_episodes(1, seed=21, size=20)[0]
    rule = play_episode(policy, episode)
    bt = play_episode(make_policy('warnsdorff-bt'), episode)
    assert rule.complete and rule.path != bt.path


def test_features_of_a_move_along_a_corridor_that_cuts_off_a_pocket():
    # The robot at (1, 1) faces right. Moving right enters a one-cell passage (row 1) with two
    # open cells ahead; the cell left of the robot, (1, 0), is then joined to nothing open.
    known = np.full((3, 5), OBSTACLE, dtype=np.uint8)
    known[1, :] = [FREE, VISITED, FREE, UNKNOWN, UNKNOWN]
    known[1, 4] = OBSTACLE
    values = tie_features(known, (1, 1), RIGHT, RIGHT)
    assert feature(values, 'turn_straight') == 1 and feature(values, 'map_right') == 1
    assert feature(values, 'ray') == pytest.approx(0.2)  # (1, 2) and (1, 3)
    assert feature(values, 'unknown_ray') == pytest.approx(0.1)
    assert feature(values, 'passage') == 1
    assert feature(values, 'cut_off_parts') == 1 and feature(values, 'small_parts') == 1
    assert feature(values, 'cut_off') == pytest.approx(np.log(2))  # the one cell (1, 0)
    assert feature(values, 'obstacles_next') == 2  # above and below (1, 2)
    back = tie_features(known, (1, 1), 2, RIGHT)  # left, the way back, from facing right
    assert feature(back, 'turn_back') == 1 and feature(back, 'map_left') == 1


def test_a_move_out_through_a_door_walks_away_from_more_of_the_unvisited_cells_near_the_robot():
    # A wall at column 3 with a door at (2, 3); the robot at (2, 4) is in the larger right room.
    known = np.full((5, 9), FREE, dtype=np.uint8)
    known[:, 3] = OBSTACLE
    known[2, 3], known[2, 4] = FREE, VISITED
    out = feature(tie_features(known, (2, 4), LEFT, RIGHT), 'left_behind')
    into = feature(tie_features(known, (2, 4), RIGHT, RIGHT), 'left_behind')
    assert 0 < into < out < 1
    alone = np.full((3, 3), OBSTACLE, dtype=np.uint8)
    alone[1, 1], alone[1, 2] = VISITED, FREE
    assert feature(tie_features(alone, (1, 1), RIGHT, RIGHT), 'left_behind') == 0  # none near


def test_a_move_up_or_down_is_named_by_its_turn_and_its_map_direction():
    known = np.full((3, 3), FREE, dtype=np.uint8)
    known[1, 1] = VISITED
    up = tie_features(known, (1, 1), UP, RIGHT)
    down = tie_features(known, (1, 1), DOWN, RIGHT)
    assert feature(up, 'turn_straight') + feature(up, 'turn_right') + feature(up, 'turn_back') == 0
    assert feature(down, 'turn_right') == 1 and feature(down, 'map_down') == 1


def test_a_rule_file_round_trips_and_a_bad_one_is_refused_with_its_name(tmp_path):
    path = tmp_path / 'rule.json'
    save_rule(path, warnsdorff_order(), {'trained_by': 'test'})
    assert np.allclose(load_rule(path).weights, warnsdorff_order())
    assert load_rule(path).settles == 'ties'
    save_rule(path, warnsdorff_order(), settles='every-move')
    assert load_rule(path).settles == 'every-move'
    assert np.isfinite(load_rule(shipped_file(SHIPPED_RULE)).weights).all()
    cases = {'unknown.json': {'weights': {'wheel_slip': 1.0}},
             'nan.json': {'weights': {'ray': float('nan')}},
             'empty.json': {},
             'settles.json': {'weights': {'ray': 1.0}, 'settles': 'the map'}}
    for name, document in cases.items():
        (tmp_path / name).write_text(json.dumps(document))
        with pytest.raises(TieRuleError, match=name):
            make_policy('warnsdorff-learned', rule=tmp_path / name)
    with pytest.raises(TieRuleError, match='missing.json'):
        load_rule(tmp_path / 'missing.json')
