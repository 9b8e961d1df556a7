"""The floor rule: a door, clutter or a game that pays on old cells hands over; a lawn never."""

import numpy as np
import pytest

from ccpp_planner.dqn.floor import (CLUTTER_CELLS, EARLY_CLUTTER_CELLS, EARLY_CLUTTER_SHARE,
                                    floor_signs, game_pays, looks_like_a_floor, PAID_MOVES,
                                    PAID_SHARE)
from ccpp_planner.game.grid import FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy

TOUR_SET = 'ccpp_dqn.pt@17,ccpp_v3_scale.pt+warnsdorff,known-tour-ties@floor'
'The shipped set (ccpp_planner.policies.dqn.MODEL_SET): known-tour-ties plays the building floors.'
FLOOR_SET = 'ccpp_dqn.pt@17,ccpp_v3_scale.pt,ccpp_v4_late.pt@floor'
'The opt-in set whose floors the v4 network plays.'
LAWN_SET = 'ccpp_dqn.pt@17,ccpp_v3_scale.pt'
'The same without a floor player.'


def lawn(rows: int = 20, cols: int = 20) -> np.ndarray:
    return np.full((rows, cols), FREE, dtype=np.uint8)


@pytest.mark.parametrize('width', [1, 2, 3])
def test_a_gap_of_one_to_three_cells_in_a_thin_wall_is_a_door(width):
    known = lawn()
    known[10, 2:16] = OBSTACLE
    known[10, 8:8 + width] = FREE
    assert floor_signs(known)[0] == 1
    assert looks_like_a_floor(known)
    assert looks_like_a_floor(known.T.copy())  # a wall along a column too


def test_a_fence_a_wide_gap_a_thick_wall_or_an_unseen_side_is_no_door():
    fence = lawn()
    fence[10, 2:16] = OBSTACLE  # a straight fence with no gap
    wide = fence.copy()
    wide[10, 7:11] = FREE  # a gap of four cells
    thick = fence.copy()
    thick[11, 2:16] = OBSTACLE
    thick[10:12, 8] = FREE  # a gap through a wall two cells thick
    unseen = fence.copy()
    unseen[10, 8] = FREE
    unseen[11, 2:16] = UNKNOWN  # the far side of the wall not yet seen
    stub = lawn()
    stub[10, 2:16] = OBSTACLE
    stub[10, 3] = FREE  # one wall cell left of the gap: a tree beside a fence, not a jamb
    for known in (fence, wide, thick, unseen, stub):
        assert floor_signs(known)[0] == 0
        assert not looks_like_a_floor(known)


def test_a_large_known_area_mostly_at_obstacles_is_a_cluttered_floor():
    known = lawn(40, 40)
    known[1::2, 1::3] = OBSTACLE  # pillars everywhere: almost every free cell touches one
    doors, traversable, at_edge = floor_signs(known)
    assert doors == 0 and traversable >= CLUTTER_CELLS and at_edge > 0.5 * traversable
    assert looks_like_a_floor(known)
    small = known[:8, :8].copy()  # the same clutter, fewer known cells than either sign needs
    assert floor_signs(small)[1] < EARLY_CLUTTER_CELLS and not looks_like_a_floor(small)


@pytest.mark.parametrize('pillar_cols, floor', [(3, True), (4, False)])
def test_early_in_a_game_a_small_known_area_at_least_half_beside_obstacles_is_a_floor(
        pillar_cols, floor):
    known = np.full((40, 40), UNKNOWN, dtype=np.uint8)
    known[:12, :12] = FREE  # what the robot has seen so far
    known[1:12:2, 1:12:pillar_cols] = OBSTACLE  # 60 % or 43 % of the free cells beside one
    doors, traversable, at_edge = floor_signs(known)
    assert doors == 0 and EARLY_CLUTTER_CELLS <= traversable < CLUTTER_CELLS
    assert (at_edge >= EARLY_CLUTTER_SHARE * traversable) == floor
    assert looks_like_a_floor(known) == floor


@pytest.mark.parametrize('moves, without_new_cell, pays', [
    (100, 19, False), (100, 20, True), (200, 20, True), (201, 20, False), (300, 30, True)])
def test_a_game_pays_once_twenty_moves_and_a_tenth_of_them_found_no_new_cell(
        moves, without_new_cell, pays):
    assert (PAID_MOVES, PAID_SHARE) == (20, 0.1)
    assert game_pays(moves, without_new_cell) == pays


def test_the_set_hands_a_lawn_over_once_its_own_game_pays_on_old_cells():
    policy = make_policy('dqn+safety')  # the shipped set; v3 plays a 32 x 32 area
    known = lawn(32, 32)  # open: neither sign of the known map holds
    known[0, 0] = VISITED
    robot, budget = (0, 0), 1000  # more than the 440 moves below: budget_left stays positive
    policy.reset(known, robot, budget)
    moves = 0

    def move(new_cell: bool) -> None:
        nonlocal moves
        moves += 1
        if new_cell:  # the cells of a sweep along the rows, one a move
            known.flat[moves] = VISITED
        policy.watch_for_floor(known, robot, budget - moves)

    for _ in range(100):
        move(new_cell=True)
    for _ in range(PAID_MOVES - 1):
        move(new_cell=False)
    assert not looks_like_a_floor(known) and not policy.on_floor
    move(new_cell=False)  # the twentieth move without a new cell, of 120
    assert policy.on_floor and policy.playing_floor()
    policy.reset(known, robot, budget - moves)  # a new game counts from its own start
    assert not policy.on_floor
    for _ in range(300):
        move(new_cell=True)
    for _ in range(PAID_MOVES):
        move(new_cell=False)
    assert not policy.on_floor  # 20 of the new game's 320 moves are under a tenth


@pytest.mark.parametrize('spec, floors', [
    ('garden:30:31:32', 0), ('garden:10:31:24', 0), ('garden:5:31:64', 0),
    ('field:10:31:48', 0), ('thesis:50:31:10', 0),
    ('rooms:10:31:40', 10), ('rooms:10:31:24', 10), ('indoor:10:31:48', 10)])
def test_the_generated_lawns_never_look_like_floors_and_the_floors_do(spec, floors):
    # The whole map known: the rule's verdict at the end of a game.
    found = [looks_like_a_floor(np.where(e.obstacles, OBSTACLE, FREE).astype(np.uint8))
             for e in parse_map_spec(spec)]
    assert sum(found) == floors


@pytest.mark.parametrize('model', [None, FLOOR_SET])
def test_the_sets_hand_a_room_to_their_floor_player_and_keep_a_garden_on_v3(model):
    from ccpp_planner.dqn.observation import TourObservation
    from ccpp_planner.policies.dqn import MODEL_SET
    assert MODEL_SET['ccpp'] == TOUR_SET
    room = next(iter(parse_map_spec('rooms:1:31:24')))
    garden = next(iter(parse_map_spec('garden:1:31:24')))
    policy = make_policy('dqn+safety', model=model)
    assert policy.plans_ahead
    played = play_episode(policy, room)
    assert played.complete and played.bumps == 0 and policy.on_floor
    if model is None:  # the shipped set: known-tour plays, v3 stays the network
        assert policy.playing_floor() and not isinstance(policy.observation, TourObservation)
    else:
        assert not policy.playing_floor() and isinstance(policy.observation, TourObservation)
    on_lawn = play_episode(policy, garden)  # the next game begins on v3 again
    assert not policy.on_floor
    lawn_set = TOUR_SET.rpartition(',')[0] if model is None else LAWN_SET  # v3 as in the set
    v3 = play_episode(make_policy('dqn+safety', model=lawn_set), garden)
    assert on_lawn.path == v3.path


def test_small_areas_stay_with_the_window_network_whatever_they_look_like():
    room = next(iter(parse_map_spec('rooms:1:31:16')))
    policy = make_policy('dqn+safety')
    gated = play_episode(policy, room)
    assert not policy.on_floor
    plain = play_episode(make_policy('dqn+safety', model=LAWN_SET), room)
    assert gated.path == plain.path


def test_a_model_set_names_one_floor_network_at_most():
    from ccpp_planner.policies.dqn import default_model, floor_model, model_set
    shipped = default_model().parent
    assert floor_model(FLOOR_SET) == shipped / 'ccpp_v4_late.pt'
    assert model_set(FLOOR_SET) == [(17, shipped / 'ccpp_dqn.pt'),
                                    (None, shipped / 'ccpp_v3_scale.pt')]
    assert floor_model('ccpp_v3_scale.pt') is None
    with pytest.raises(ValueError, match='more than one @floor'):
        floor_model('ccpp_v3_scale.pt,a.pt@floor,b.pt@floor')


def test_a_planner_named_as_the_floor_part_plays_the_floor_move_for_move_after_the_switch():
    from ccpp_planner.game.coverage_game import CoverageGames
    room = next(iter(parse_map_spec('rooms:1:31:24')))
    policy = make_policy('dqn+safety')  # the shipped set
    assert policy.floor is None and policy.floor_planner.name == 'known-tour-ties'
    assert policy.plans_ahead and policy.plans_ahead_on((24, 24))
    assert not policy.plans_ahead_on((16, 16))  # v2 plays there, and never hands over

    def new_game():
        game = CoverageGames(1, *room.obstacles.shape)
        game.reset_game(0, room.obstacles, room.start, room.budget)
        return game

    def state(game):
        return game.known[0], (int(game.robot[0, 0]), int(game.robot[0, 1])), int(
            game.budget_left[0])

    game, v3_moves = new_game(), []
    policy.reset(*state(game))
    while not policy.on_floor:
        v3_moves.append(policy.act(*state(game)))
        game.step(np.array(v3_moves[-1:]))
    handed_over = v3_moves.pop()  # the decision that handed the game over took the tour's move
    assert v3_moves  # v3 made the first moves
    # From that decision on, the moves are known-tour-ties' own: the registered planner, started on
    # that decision's state, makes the same moves to the end.
    twin = new_game()
    for move in v3_moves:
        twin.step(np.array([move]))
    tour = make_policy('known-tour-ties')
    tour.reset(*state(twin))
    assert tour.act(*state(twin)) == handed_over
    twin.step(np.array([handed_over]))
    while not game.done[0]:
        game.step(np.array([policy.act(*state(game))]))
        twin.step(np.array([tour.act(*state(twin))]))
        assert (game.robot == twin.robot).all()
    assert twin.done[0] and game.complete[0] and int(game.bumps[0]) == 0


def test_the_shipped_set_plans_its_floor_tours_on_a_worker_with_the_same_moves():
    from ccpp_planner.runtime.plan_worker import start_plan_worker
    room = next(iter(parse_map_spec('rooms:1:32:24')))
    alone = play_episode(make_policy('dqn+safety'), room)
    worker = start_plan_worker()
    try:
        policy = make_policy('dqn+safety')
        ahead = play_episode(policy, room, plan_worker=worker)
    finally:
        worker.shutdown()
    assert policy.playing_floor() and alone.complete and ahead.path == alone.path


def test_a_floor_part_must_name_a_network_file_or_a_classical_planner():
    with pytest.raises(ValueError, match='neither a network file nor a planner'):
        make_policy('dqn+safety', model='ccpp_v3_scale.pt,no-such-planner@floor')
    with pytest.raises(ValueError, match='a network policy cannot play the floors'):
        make_policy('dqn+safety', model='ccpp_v3_scale.pt,dqn+safety@floor')
