"""The multi-scale observation (ccpp v3): four scales around the robot that see the whole area."""

import json

import numpy as np
import pytest
import torch

from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import (EgocentricFeatures, EgocentricObservation,
                                          make_observation, MultiScaleObservation,
                                          ObservationSpec, plans_a_tour, TourObservation)
from ccpp_planner.dqn.policy_file import export_policy, load_policy, PolicyFileError, sidecar_path
from ccpp_planner.game.grid import FREE, OBSTACLE, UNKNOWN, VISITED

OBSTACLE_OR_OUTSIDE, FREE_UNVISITED, VISITED_CELLS, UNKNOWN_CELLS, FRONTIER = range(5)


def random_known(rng, rows, cols):
    known = rng.choice([UNKNOWN, FREE, OBSTACLE, VISITED], size=(rows, cols),
                       p=[0.4, 0.3, 0.1, 0.2]).astype(np.uint8)
    return known


def level(fraction):
    """Return the uint8 a plane holds for a block with `fraction` of its cells in a channel."""
    return round(255 * np.sqrt(fraction))


def observe(observation, known, robot):
    spec = observation.spec
    planes = np.zeros((spec.planes, spec.height, spec.width), dtype=np.uint8)
    features = np.zeros(spec.features, dtype=np.float32)
    observation.build_one(known, robot, 100, planes, features)
    return planes, features


def test_the_finest_scale_is_the_v2_window_and_the_features_are_the_same():
    rng = np.random.default_rng(0)
    known = random_known(rng, 20, 30)
    robot = (3, 27)
    fine, features = observe(MultiScaleObservation(), known, robot)
    window, same_features = observe(EgocentricObservation(), known, robot)
    assert (fine[:4] == 255 * window).all()  # obstacle/outside, free, visited, unknown
    assert (features == same_features).all()


def test_each_block_holds_the_fraction_of_its_cells_in_each_channel():
    known = np.full((64, 64), FREE, dtype=np.uint8)
    known[:, 40:] = UNKNOWN
    known[10:19, 10:19] = VISITED
    robot = (14, 14 + 27)  # the 27-cell block one to the left covers columns 0..26
    planes, _ = observe(MultiScaleObservation(), known, robot)
    coarse = planes[15:20]  # scale 27
    k = 5
    left = coarse[:, k, k - 1]  # rows 1..27, columns 1..27
    assert left[VISITED_CELLS] == level(81 / 729)
    assert left[FREE_UNVISITED] == level((729 - 81) / 729)
    here = coarse[:, k, k]  # rows 1..27, columns 28..54: 12 free, 15 unknown columns
    assert here[UNKNOWN_CELLS] == level(15 / 27)
    assert here[FRONTIER] == level(1 / 27)  # column 39 borders the unknown
    far = coarse[:, k, k + 2]  # columns 82..108: outside the map
    assert far[OBSTACLE_OR_OUTSIDE] == 255 and far[1:].sum() == 0


def blocks_counted_one_by_one(known, robot, k=5):
    """Return the planes by their definition: each block's cells counted, channel by channel."""
    rows, cols = known.shape
    unknown = np.pad(known == UNKNOWN, 1)
    beside = unknown[:-2, 1:-1] | unknown[2:, 1:-1] | unknown[1:-1, :-2] | unknown[1:-1, 2:]
    channels = [known == OBSTACLE, known == FREE, known == VISITED, known == UNKNOWN,
                beside & ((known == FREE) | (known == VISITED))]
    planes = np.zeros((20, 2 * k + 1, 2 * k + 1), dtype=np.uint8)
    for s, b in enumerate(MultiScaleObservation.SCALES):
        for i in range(2 * k + 1):
            for j in range(2 * k + 1):
                top, left = robot[0] + (i - k) * b - b // 2, robot[1] + (j - k) * b - b // 2
                cells = [(r, c) for r in range(top, top + b) for c in range(left, left + b)]
                inside = [(r, c) for r, c in cells if 0 <= r < rows and 0 <= c < cols]
                for channel, plane in enumerate(channels):
                    count = sum(int(plane[cell]) for cell in inside)
                    if channel == OBSTACLE_OR_OUTSIDE:
                        count += len(cells) - len(inside)
                    planes[5 * s + channel, i, j] = level(count / len(cells))
    return planes


@pytest.mark.parametrize('shape, robot', [((64, 64), (30, 30)), ((23, 41), (0, 40)),
                                          ((5, 70), (4, 1)), ((50, 3), (26, 2))])
def test_the_planes_are_every_blocks_fractions_counted_one_by_one(shape, robot):
    # Built fast (the map summed into 3 x 3 blocks, one integral image); checked by definition.
    known = random_known(np.random.default_rng(sum(shape)), *shape)
    planes, _ = observe(MultiScaleObservation(), known, robot)
    assert (planes == blocks_counted_one_by_one(known, robot)).all()


def test_the_coarsest_scale_sees_all_of_a_64_by_64_area_from_any_cell():
    known = np.full((64, 64), FREE, dtype=np.uint8)
    for robot in [(0, 0), (63, 63), (0, 63), (31, 17)]:
        known_with_one = known.copy()
        far_corner = (63 - robot[0], 63 - robot[1])
        known_with_one[far_corner] = VISITED
        planes, _ = observe(MultiScaleObservation(), known_with_one, robot)
        assert planes[15 + VISITED_CELLS].sum() > 0, f'{far_corner} unseen from {robot}'


def test_a_v3_network_exports_loads_and_decides_on_any_map_size(tmp_path):
    spec = MultiScaleObservation().spec
    assert (spec.preset, spec.version, spec.planes) == ('ccpp', 3, 20)
    path = export_policy(make_network(spec), spec, tmp_path / 'v3.pt')
    module, loaded, _ = load_policy(path)
    assert loaded == spec and isinstance(make_observation(loaded), MultiScaleObservation)
    observation = make_observation(loaded)
    for size in (10, 37, 64):
        known = random_known(np.random.default_rng(size), size, size)
        planes, features = observation.build(known[None], np.array([[size // 2, 1]]),
                                             np.array([50]))
        q = module(torch.from_numpy(planes).float(), torch.from_numpy(features))
        assert q.shape == (1, 4) and torch.isfinite(q).all()


def test_a_policy_file_of_an_observation_version_this_code_does_not_build_is_refused(tmp_path):
    spec = MultiScaleObservation().spec
    path = export_policy(make_network(spec), spec, tmp_path / 'v3.pt')
    sidecar = json.loads(sidecar_path(path).read_text())
    sidecar['observation']['version'] = 9
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(PolicyFileError, match='v9 is not one this code builds'):
        load_policy(path)
    assert ObservationSpec('ccpp', 4, 11, 11, 30, version=2).version == 2


@pytest.mark.parametrize('late', [True, False])
def test_v4_is_v3_plus_the_move_known_tour_would_make_in_the_same_game(late):
    # Planned late (the default), the tour is the one a worker plans while the robot drives.
    from ccpp_planner.game.coverage_game import CoverageGames
    from ccpp_planner.game.maps import parse_map_spec
    from ccpp_planner.game.search import action_towards, blocked_moves
    from ccpp_planner.policies.tour import KnownTourPlanner, one_decision_late
    episode = next(iter(parse_map_spec('rooms:1:5:20')))
    game = CoverageGames(1, *episode.obstacles.shape)
    game.reset_game(0, episode.obstacles, episode.start, episode.budget)
    v3, v4 = MultiScaleObservation(), TourObservation(late=late)
    assert TourObservation().late
    assert (v4.spec.version, v4.spec.features) == (4, 34) and v4.spec.planes == v3.spec.planes
    tour = KnownTourPlanner(late=late)
    start = (int(game.robot[0, 0]), int(game.robot[0, 1]))
    tour.reset(game.known[0], start, episode.budget)
    for _ in range(60):  # the robot follows the tour's own moves
        planes3, features3 = v3.build(game.known, game.robot, game.budget_left)
        planes4, features4 = v4.build(game.known, game.robot, game.budget_left)
        assert (planes3 == planes4).all() and (features3 == features4[:, :30]).all()
        robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
        move = tour.act(game.known[0], robot, int(game.budget_left[0]))
        one_hot = features4[0, EgocentricFeatures.TOUR_FIRST_MOVE]
        assert one_hot.sum() == 1 and one_hot[move] == 1
        game.step(np.array([move]))
    # Moved against the tour, the feature plans afresh from where the robot stands.
    robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
    toured = tour.act(game.known[0], robot, int(game.budget_left[0]))
    against = next(a for a in range(4)
                   if a != toured and not blocked_moves(game.known[0], robot)[a])
    before = game.known[0].copy()
    v4.build(game.known, game.robot, game.budget_left)
    game.step(np.array([against]))
    robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
    seen = one_decision_late(before, game.known[0], robot) if late else game.known[0]
    route = KnownTourPlanner().plan(seen, robot).route
    _, features = v4.build(game.known, game.robot, game.budget_left)
    assert features[0, 30 + action_towards(robot, route[0])] == 1


def test_v4_holds_no_tour_move_when_nothing_is_left_to_cover():
    known = np.full((8, 8), VISITED, dtype=np.uint8)
    known[0, :] = OBSTACLE
    planes, features = TourObservation().build(known[None], np.array([[4, 4]]), np.array([10]))
    assert features.shape == (1, 34) and features[0, 30:].sum() == 0


def test_a_v4_network_exports_loads_and_builds_its_own_observation(tmp_path):
    spec = TourObservation().spec
    path = export_policy(make_network(spec), spec, tmp_path / 'v4.pt')
    _, loaded, _ = load_policy(path)
    assert loaded == spec and isinstance(make_observation(loaded), TourObservation)


@pytest.mark.parametrize('model', ['ccpp_v4_tour.pt', 'ccpp_v4_late.pt'])
def test_the_kept_v4_networks_load_by_their_bare_names_and_cover_a_room_floor(model):
    from ccpp_planner.game.maps import parse_map_spec
    from ccpp_planner.policies.registry import make_policy
    from ccpp_planner.policies.play import play_episode
    policy = make_policy('dqn+safety', model=model)
    assert isinstance(policy.observation, TourObservation)
    episode, = parse_map_spec('rooms:1:3:20')
    result = play_episode(policy, episode)
    assert result.complete and result.coverage == 1.0


def test_only_the_v4_observation_plans_a_tour_so_only_its_networks_plan_ahead():
    assert plans_a_tour(TourObservation().spec)
    assert not plans_a_tour(MultiScaleObservation().spec)
    assert not plans_a_tour(EgocentricObservation().spec)
