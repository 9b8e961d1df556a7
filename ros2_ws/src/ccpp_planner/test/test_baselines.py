"""Classical planners: the backtracking ones cover everything reachable and never bump."""

import os
import signal

import numpy as np
import pytest

from ccpp_planner.game.coverage_game import replay_path
from ccpp_planner.game.grid import neighbour
from ccpp_planner.game.maps import Episode, garden_episodes, parse_map_spec, thesis_episodes
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import CLASSICAL_POLICIES, make_policy
from ccpp_planner.policies.tie_rule import TIE_FEATURES
from ccpp_planner.policies.tour import (KnownTourPlanner, one_decision_late, tied_first_cities,
                                        warnsdorff_tour_rule)
from ccpp_planner.runtime.plan_worker import start_plan_worker


@pytest.mark.parametrize('name', ['spiral-bt', 'boustrophedon-bt', 'greedy', 'warnsdorff-bt',
                                  'known-tour', 'known-tour-ties'])
def test_backtracking_planners_cover_every_reachable_cell_given_enough_budget(name):
    policy = make_policy(name)
    # known-tour solves a tour on the known map at every decision: on two 24 x 24 gardens that
    # alone took 40 s of the test run, so it covers gardens of 16 and fewer thesis maps.
    tour = name.startswith('known-tour')
    episodes = (thesis_episodes(10 if tour else 30, seed=2)
                + garden_episodes(2, seed=4, size=16 if tour else 24))
    for episode in episodes:
        episode.budget = 10 * episode.reachable.sum()
        result = play_episode(policy, episode)
        assert result.complete, f'{name} left cells on {episode.map_id}'
        assert result.bumps == 0


def test_rollout_planner_covers_every_reachable_cell_and_never_enters_a_known_obstacle():
    policy = make_policy('warnsdorff-rollout')
    for episode in thesis_episodes(8, seed=2):
        episode.budget = 10 * episode.reachable.sum()
        result = play_episode(policy, episode)
        assert result.complete and result.bumps == 0


def test_rollout_planner_finishes_sooner_than_its_base_where_the_base_leaves_a_cell_behind():
    # A held-out selection map where warnsdorff-bt needs 91 moves for 85 cells and comes back
    # for a cell it passed; the rollouts on the known map see that before moving on.
    episode = thesis_episodes(2, seed=1_000_000)[1]
    base = play_episode(make_policy('warnsdorff-bt'), episode)
    rollout = play_episode(make_policy('warnsdorff-rollout'), episode)
    assert base.complete and rollout.complete
    assert rollout.moves < base.moves and rollout.revisits < base.revisits


def test_greedy_walks_around_a_wall_it_discovers():
    obstacles = np.zeros((7, 7), dtype=bool)
    obstacles[3, :6] = True
    result = play_episode(make_policy('greedy'), Episode('wall', obstacles, (0, 0), 200))
    assert result.complete and replay_path(Episode('wall', obstacles, (0, 0), 200),
                                           result.path)['covered'] == 43


def test_warnsdorff_ties_departs_from_warnsdorff_bt_only_where_its_rule_ties():
    from ccpp_planner.game.coverage_game import CoverageGames
    from ccpp_planner.game.search import onward_degree
    from ccpp_planner.policies.classical import is_unvisited_free
    from ccpp_planner.policies.play import play_games

    episode = garden_episodes(1, seed=21, size=20)[0]
    game = CoverageGames(1, 20, 20)
    game.reset_game(0, episode.obstacles, episode.start, episode.budget)
    ties, bt = make_policy('warnsdorff-ties'), make_policy('warnsdorff-bt')
    start = (int(game.robot[0, 0]), int(game.robot[0, 1]))
    ties.reset(game.known[0], start, episode.budget)
    bt.reset(game.known[0], start, episode.budget)
    departures = 0

    def decide(live):
        nonlocal departures
        known, left = game.known[0], int(game.budget_left[0])
        robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
        own, chosen = bt.act(known, robot, left), ties.act(known, robot, left)
        if own != chosen:
            departures += 1
            degrees = {a: onward_degree(known, neighbour(robot, a), robot) for a in range(4)
                       if is_unvisited_free(known, neighbour(robot, a))}
            assert own in degrees and chosen in degrees
            assert degrees[own] == degrees[chosen] == min(degrees.values())
            bt.moved(chosen)
        return np.array([chosen])
    play_games(game, decide)
    assert ties.ties > departures > 0


def test_warnsdorff_ties_covers_held_out_gardens_in_fewer_moves_than_warnsdorff_bt():
    # The point of the planner (docs/benchmark.md section 1b has the benchmark's figures).
    episodes = garden_episodes(3, seed=21, size=20)
    ties = [play_episode(make_policy('warnsdorff-ties'), e) for e in episodes]
    bt = [play_episode(make_policy('warnsdorff-bt'), e) for e in episodes]
    assert all(r.complete and r.bumps == 0 for r in ties)
    assert sum(r.moves for r in ties) < sum(r.moves for r in bt)


@pytest.mark.parametrize('name', CLASSICAL_POLICIES)
def test_every_classical_path_is_legal(name):
    for episode in thesis_episodes(10, seed=9):
        result = play_episode(make_policy(name, seed=1), episode)
        derived = replay_path(episode, result.path)
        assert derived == {'moves': result.moves, 'covered': result.covered,
                           'revisits': result.revisits, 'bumps': result.bumps}


def test_warnsdorff_visits_a_dead_end_cell_first_where_the_spiral_drives_on():
    # The cell below the start, (1, 0), is a dead end (obstacles below and right of it).
    obstacles = np.zeros((4, 4), dtype=bool)
    obstacles[2, 0] = obstacles[1, 1] = True
    episode = Episode('pocket', obstacles, (0, 0), 100)
    warnsdorff = play_episode(make_policy('warnsdorff-bt'), episode)
    spiral = play_episode(make_policy('spiral-bt'), episode)
    assert warnsdorff.path[1] == (1, 0) and spiral.path[1] == (0, 1)
    assert warnsdorff.complete and warnsdorff.revisits < spiral.revisits


def test_unknown_policy_names_list_every_known_one_the_learned_ones_too():
    with pytest.raises(KeyError) as error:
        make_policy('astar')
    for name in ('greedy', 'warnsdorff-rollout', 'dqn', 'dqn+safety', 'dqn-rollout'):
        assert name in str(error.value)


@pytest.mark.parametrize('name', ['spiral-bt', 'boustrophedon-bt', 'warnsdorff-bt', 'known-tour'])
def test_a_backtracking_planner_moved_off_its_route_replans_from_where_it_is(name):
    policy = make_policy(name)
    known = np.full((6, 6), 3, dtype=np.uint8)  # all visited but one far cell
    known[5, 5] = 1
    policy.reset(known, (0, 0), 100)
    policy.act(known, (0, 0), 100)
    assert policy.route, 'stuck, it planned a route to the far cell'
    action = policy.act(known, (2, 2), 99)  # a safety layer moved the robot elsewhere
    assert policy.route[-1] == (5, 5) and len(policy.route) == 6, 'a shortest path from (2, 2)'
    assert neighbour((2, 2), action) == policy.route[0], 'the move follows the new route'


@pytest.mark.parametrize('planner, baseline', [('known-tour', 'warnsdorff-bt'),
                                               ('known-tour-ties', 'known-tour')])
def test_a_tour_covers_cluttered_floors_in_fewer_moves_than_the_planner_it_improves_on(
        planner, baseline):
    # The point of known-tour (docs/benchmark.md, "known-tour"): on floors with pockets it visits
    # each pocket while it is next to it. The point of known-tour-ties (docs/benchmark.md,
    # "known-tour-ties"): the pockets an equally short tour would leave for later are covered
    # while the robot is next to them. Seed 5 is neither a tuning nor a held-out seed.
    episodes = list(parse_map_spec('indoor:3:5:32'))
    better = [play_episode(make_policy(planner), e) for e in episodes]
    base = [play_episode(make_policy(baseline), e) for e in episodes]
    assert all(r.complete and r.bumps == 0 for r in better)
    assert sum(r.moves for r in better) < sum(r.moves for r in base)


def test_a_tours_tied_first_cities_are_those_that_begin_an_equally_short_path():
    # A 2 x 2 block, the robot in a corner (city 0 at (0, 0); cities 1 to 3 at (0, 1), (1, 0),
    # (1, 1)): right first (0-1-3-2) and down first (0-2-3-1) both take 3 steps.
    cells = np.array([(0, 0), (0, 1), (1, 0), (1, 1)])
    distances = np.abs(cells[:, None] - cells[None]).sum(axis=2)
    assert tied_first_cities(distances, [0, 1, 3, 2]) == [2]
    # A corridor of five cells, the robot in the middle (cities 1 to 4 at cells 0, 1, 3, 4):
    # left first (2-1-0-3-4) takes 6 steps, and so does cell 0 first, over cell 1. Right first
    # (2-3-4-1-0) is as short, but it moves two cities to the front: one change does not see it.
    cells = np.array([2, 0, 1, 3, 4])
    distances = np.abs(np.subtract.outer(cells, cells))
    assert tied_first_cities(distances, [0, 2, 1, 3, 4]) == [1]
    # From the corridor's end there is one shortest path, and nothing ties with it.
    cells = np.arange(5)
    distances = np.abs(np.subtract.outer(cells, cells))
    assert tied_first_cities(distances, [0, 1, 2, 3, 4]) == []


def tied_block():
    """Return a 3 x 3 known map: a 2 x 2 block of free cells, an unknown cell right of its top."""
    known = np.full((3, 3), 2, dtype=np.uint8)   # obstacles
    known[0:2, 0:2] = 1                          # free, unvisited
    known[0, 0] = 3                              # the robot's cell, visited
    known[0, 2] = 0                              # unknown
    return known


def test_known_tour_ties_steps_first_onto_the_tied_cell_with_fewer_onward_cells():
    # A 2 x 2 block of free cells, the robot in its top-left corner; the cell right of it also
    # borders an unknown cell. Right first and down first are tours of the same 3 steps, and LKH
    # plans right. Warnsdorff's rule takes the tied cell with fewer onward cells, down (1, 0),
    # and plans afresh from there.
    known = tied_block()
    plain, tied = make_policy('known-tour', late=False), make_policy('known-tour-ties', late=False)
    for policy in (plain, tied):
        policy.reset(known, (0, 0), 100)
    assert plain.act(known, (0, 0), 100) == 3 and plain.route == [(0, 1)], 'right'
    assert tied.act(known, (0, 0), 100) == 1 and tied.route == [(1, 0)], 'down'


def test_a_learned_tour_rule_starts_from_known_tour_ties_own_moves():
    # ccpp-train-ties --planner known-tour-ties searches from these weights: they must play
    # known-tour-ties' game move for move, or the search's first mean is not the baseline.
    episode = next(iter(parse_map_spec('indoor:1:5:32')))
    ties = play_episode(make_policy('known-tour-ties'), episode)
    learned = play_episode(KnownTourPlanner(ties='learned', weights=warnsdorff_tour_rule()),
                           episode)
    assert learned.complete and learned.path == ties.path


def test_a_learned_tour_rule_weighs_the_tied_moves_features():
    # The 2 x 2 block of the test above: right (0, 1) borders an unknown cell, down (1, 0) does
    # not. Warnsdorff's rule goes down; a rule that prefers unknown cells ahead goes right.
    known = tied_block()
    weights = np.zeros(len(TIE_FEATURES))
    weights[TIE_FEATURES.index('unknown_ray')] = 10.0
    policy = KnownTourPlanner(late=False, ties='learned', weights=weights)
    policy.reset(known, (0, 0), 100)
    assert policy.act(known, (0, 0), 100) == 3, 'right'
    start = KnownTourPlanner(late=False, ties='learned', weights=warnsdorff_tour_rule())
    start.reset(known, (0, 0), 100)
    assert start.act(known, (0, 0), 100) == 1, 'down, as known-tour-ties'
    with pytest.raises(ValueError, match='known-tour tie weights'):
        KnownTourPlanner(ties='learned', weights=[1.0, 2.0])


def test_known_tour_plays_the_same_path_every_time():
    # Its solver is capped by trials, not by time: the benchmark's games repeat on any machine.
    episode = next(iter(parse_map_spec('rooms:1:6:20')))
    first = play_episode(make_policy('known-tour'), episode)
    again = play_episode(make_policy('known-tour'), episode)
    assert first.complete and first.path == again.path


def test_known_tour_holds_its_target_while_the_route_there_stays_open():
    # Replanned every move, the nearest cells shift with the robot and the first city can swing
    # from one side to the other; the planner keeps its target until it is reached.
    # Planned on the present map, so that each change counts at once.
    known = np.full((3, 9), 3, dtype=np.uint8)
    known[2, 8] = 1
    policy = make_policy('known-tour', late=False)
    policy.reset(known, (0, 4), 100)
    robot = neighbour((0, 4), policy.act(known, (0, 4), 100))
    target = policy.route[-1]
    known[0, 3] = 1  # a cell left behind turns up next to where the robot was
    robot = neighbour(robot, policy.act(known, robot, 99))
    assert target == (2, 8) and policy.route[-1] == target
    known[2, 8] = 2  # the target turns out to be an obstacle: the planner turns to what is left
    policy.act(known, robot, 98)
    assert policy.route[-1] == (0, 3)


@pytest.mark.parametrize('option', [{'horizon': 0}, {'trials': 0}, {'ties': 'rollout'},
                                    {'ties': 'learned'}])
def test_known_tour_refuses_a_horizon_or_trials_below_one_or_an_unknown_or_empty_tie_rule(
        option):
    with pytest.raises(ValueError, match='known-tour'):
        make_policy('known-tour', **option)


def test_known_tour_planned_late_follows_the_map_of_the_decision_before():
    # What a plan made while the robot drives could know: the last decision's map, the cell the
    # robot drove to counted visited, and nothing the camera saw on the way.
    known = np.full((1, 6), 1, dtype=np.uint8)
    known[0, 0] = 3
    late = KnownTourPlanner(late=True)
    late.reset(known, (0, 0), 50)
    assert late.act(known, (0, 0), 50) == 3 and late.route[-1] == (0, 1)  # right, the nearest
    seen_on_the_way = known.copy()
    seen_on_the_way[0, 1] = 3   # the robot is on (0, 1) now ...
    seen_on_the_way[0, 2] = 2   # ... and sees an obstacle beyond it
    assert one_decision_late(known, seen_on_the_way, (0, 1))[0, 2] == 1
    late.act(seen_on_the_way, (0, 1), 49)
    assert late.route[-1] == (0, 2), 'planned on the map before the obstacle was seen'


@pytest.mark.parametrize('name', ['known-tour', 'known-tour-ties'])
def test_known_tour_planned_late_plays_the_same_path_with_a_plan_worker_as_without(name):
    # The node's worker process makes each next plan while the robot drives; no move changes.
    episode = next(iter(parse_map_spec('rooms:1:6:20')))
    alone = play_episode(make_policy(name), episode)
    worker = start_plan_worker()
    try:
        policy = make_policy(name)
        assert policy.late
        planned = []
        heading_for = policy.heading_for

        def counting(cell, worker=None):
            heading_for(cell, worker)
            planned.append(policy.ahead is not None and policy.ahead.plan is not None)
        policy.heading_for = counting  # type: ignore[method-assign]
        ahead = play_episode(policy, episode, plan_worker=worker)
    finally:
        worker.shutdown()
    assert alone.complete and ahead.path == alone.path
    assert sum(planned) >= 10, 'the worker made the plans'


def test_known_tour_plays_on_unchanged_when_its_plan_worker_is_gone():
    # A worker that died or was shut down costs the decision its time, never a move.
    episode = next(iter(parse_map_spec('rooms:1:6:16')))
    alone = play_episode(make_policy('known-tour'), episode)
    worker = start_plan_worker()
    worker.shutdown()
    assert play_episode(make_policy('known-tour'), episode, plan_worker=worker).path == alone.path


def test_known_tour_plays_on_unchanged_when_its_plan_worker_process_is_killed_mid_game():
    # The worker dies (killed, out of memory) part way through: the plans are made in the
    # decision until a fresh worker is ready, no move changes, and the worker says what
    # became of it (the restart itself: test_plan_worker.py).
    episode = next(iter(parse_map_spec('rooms:1:6:16')))
    alone = play_episode(make_policy('known-tour'), episode)
    worker = start_plan_worker()
    assert worker.failure is None and worker.pid is not None
    policy = KnownTourPlanner(late=True)
    heading_for, told = policy.heading_for, []

    def killing(cell, worker=None):
        told.append(cell)
        if len(told) == 10:
            os.kill(worker.pid, signal.SIGKILL)
        heading_for(cell, worker)
    policy.heading_for = killing  # type: ignore[method-assign]
    try:
        killed = play_episode(policy, episode, plan_worker=worker)
    finally:
        worker.shutdown()
    assert len(told) > 20 and killed.path == alone.path
    assert worker.failure is not None and 'died' in worker.failure and worker.deaths == 1
