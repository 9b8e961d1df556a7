"""The multi-scale observation (ccpp v3): four scales around the robot that see the whole area."""

import json

import numpy as np
import pytest
import torch

from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import (EgocentricObservation, make_observation,
                                          MultiScaleObservation, ObservationSpec)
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
