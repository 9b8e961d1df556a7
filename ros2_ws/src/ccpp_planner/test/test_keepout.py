"""Keep-out zones: forbidden to every move, never counted as uncovered; and the any-part rule."""

import math

from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest

from ccpp_planner.game.grid import FREE, OBSTACLE, UNKNOWN
from ccpp_planner.policies.registry import make_policy
from ccpp_planner.runtime.coverage_map import CoverageMap, Pose2D
from ccpp_planner.runtime.coverage_run import CoverageRun, RunLimits, RunState
from ccpp_planner.runtime.inputs import KeepoutZonesError, parse_keepout_zones

LIMITS = RunLimits(odom_timeout=1e9, perception_timeout=1e9, look_timeout=2.0,
                   move_timeout=1e9, stall_timeout=1e9)


def drive(run, limit=2000):
    """Play a run on a known map: each target is reached at once (odometry placed on it)."""
    now = 0.0
    run.start()
    for _ in range(limit):
        now += 0.05
        run.last_perception = now
        run.control(now)
        if run.state == RunState.DONE:
            return
        if run.target is not None:
            x, y = run.map.centre_of(run.target)
            run.odometry(Pose2D(x, y, 0.0), now)
    raise AssertionError(f'run not over after {limit} steps: {run.state} {run.reason}')


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 100_000),
       policy=st.sampled_from(['warnsdorff-bt', 'greedy', 'dqn+safety', 'random']))
def test_no_move_of_any_planner_enters_a_keep_out_cell(seed, policy):
    rng = np.random.default_rng(seed)
    rows, cols = 7, 8
    coverage_map = CoverageMap(rows, cols, 1.0, 0.0, 0.0)
    obstacles = rng.random((rows, cols)) < 0.1
    keepout = rng.random((rows, cols)) < 0.15
    start = (int(rng.integers(rows)), int(rng.integers(cols)))
    obstacles[start] = keepout[start] = False
    coverage_map.states[:] = np.where(obstacles, OBSTACLE, FREE)
    run = CoverageRun(coverage_map, make_policy(policy, seed=seed), 400, LIMITS)
    run.keep_out(keepout)
    x, y = coverage_map.centre_of(start)
    run.odometry(Pose2D(x, y, 0.0), 0.0)
    drive(run)
    entered = [cell for cell in run.counters.path if keepout[cell]]
    assert not entered, f'{policy} entered keep-out cells {entered}'
    counts = run.map.counts(run.robot)
    if run.reason == 'complete':
        # Keep-out cells are not uncovered: complete means every allowed reachable cell.
        assert counts['covered_cells'] == counts['reachable_known_cells']


def test_a_polygon_forbids_every_cell_any_part_of_which_it_covers():
    m = CoverageMap(4, 4, 0.5, 0.0, 0.0)  # cells of 0.5 m, row 0 at the top (y 1.5..2.0)
    forbidden = m.forbidden_by_polygons(parse_keepout_zones(
        '[[[0.9, 0.1], [1.1, 0.1], [1.1, 0.4], [0.9, 0.4]]]'))
    # x 0.9..1.1 straddles columns 1 and 2; y 0.1..0.4 lies in the bottom row (row 3).
    assert set(zip(*np.nonzero(forbidden))) == {(3, 1), (3, 2)}
    thin = m.forbidden_by_polygons([[(0.2, 1.2), (0.21, 1.2), (0.2, 1.21)]])
    assert set(zip(*np.nonzero(thin))) == {(1, 0)}  # a sliver smaller than the fine grid


def test_a_prior_cell_that_touches_a_corner_blocks_the_coverage_cell_the_centre_rule_kept():
    m = CoverageMap(2, 2, 1.0, 0.0, 0.0)
    prior = np.zeros((20, 20), dtype=np.int8)  # 0.1 m cells over the 2 x 2 m area
    prior[9, 9] = 100  # x, y in 0.9..1.0: the corner of the lower-left coverage cell
    allowed = m.allowed_by_prior(prior, 0.1, (0.0, 0.0))
    assert allowed.tolist() == [[True, True], [False, True]]
    larger = m.allowed_by_prior(np.zeros((15, 20), dtype=np.int8), 0.1, (0.0, 0.0))
    assert larger.tolist() == [[False, False], [True, True]]  # off the prior map: outside


def test_a_rotated_prior_map_is_placed_by_its_origin_yaw():
    m = CoverageMap(2, 4, 1.0, 0.0, 0.0)  # x 0..4, y 0..2
    prior = np.zeros((4, 2), dtype=np.int8)  # 4 rows along its y, 2 columns along its x
    prior[0, :] = 100  # its first row, which lies along odom x = 0..1 once turned by +90°
    # Turned by +90° about its origin at (2, 0): its x axis is odom +y, its y axis odom -x.
    allowed = m.allowed_by_prior(prior, 1.0, (2.0, 0.0), math.pi / 2)
    # Its rows 0..3 cover odom x 2..-2 going -x: row 0 is x 1..2, row 1 x 0..1; cells at x > 2
    # are off the prior map.
    assert allowed.tolist() == [[True, False, False, False], [True, False, False, False]]


def test_keep_out_cells_are_drawn_blocked_and_a_released_zone_becomes_unknown_again():
    m = CoverageMap(3, 3, 1.0, 0.0, 0.0)
    m.states[:] = FREE
    forbidden = np.zeros((3, 3), dtype=bool)
    forbidden[0, :] = True
    m.set_keepout(forbidden)
    assert (m.states[0] == OBSTACLE).all() and m.keepout[0].all()
    m.set_keepout(np.zeros((3, 3), dtype=bool))
    assert (m.states[0] == UNKNOWN).all() and not m.outside.any()


@pytest.mark.parametrize('text', ['[[1, 2]]', 'not: [a list', '[[[0, 0], [1, 0]]]',
                                  '[[[0, 0], [1, 0], [1, .nan]]]', '{a: 1}'])
def test_a_malformed_keepout_zones_parameter_is_refused_naming_what_is_wrong(text):
    with pytest.raises(KeepoutZonesError, match='keepout_zones'):
        parse_keepout_zones(text)
