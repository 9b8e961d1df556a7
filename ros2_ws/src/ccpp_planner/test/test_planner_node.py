"""planner_node on real rclpy executors: safety, staleness, resume, dynamic obstacles, services."""

import os
from pathlib import Path
import signal
import sys

from ccpp_msgs.msg import CoverageStatus
from ccpp_msgs.srv import PauseCoverage, ResetCoverage, StartCoverage
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from hypothesis import given, HealthCheck, settings, strategies as st
from nav_msgs.msg import OccupancyGrid, Odometry
import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time

from ccpp_planner.dqn.policy_file import PolicyFileError
from ccpp_planner.game.grid import OBSTACLE
from ccpp_planner.planner_node import PlannerNode, PolicyChoiceError
from ccpp_planner.policies.tie_rule import TieRuleError
from ccpp_planner.runtime.coverage_run import RunState

sys.path.insert(0, str(Path(__file__).resolve().parent))
from grid_world import GridWorld  # noqa: E402, I100, I202  the test folder's helper

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def planner(ros, rows=6, cols=6, **overrides):
    values = {'map_rows': rows, 'map_cols': cols, 'map_origin_x': 0.0, 'map_origin_y': 0.0,
              'cell_size': 0.5, 'control_rate': 50.0, 'status_rate': 10.0,
              'max_linear': 2.0, 'max_angular': 6.0, 'linear_gain': 8.0, 'angular_gain': 12.0,
              'heading_tolerance': 0.05,
              'position_tolerance': 0.04, 'odom_timeout': 0.5, 'perception_timeout': 0.5,
              'odom_hold_age': 0.08,  # at 2 m/s and 50 Hz: at most 4 Twists (16 cm) on one pose
              'budget': 100}
    values.update(overrides)
    return ros.add(PlannerNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()]))


def call(ros, world, service_type, name, **fields):
    """Call a service while the world keeps publishing (so that no input goes stale)."""
    client = ros.node(f'client_{name}_{len(ros.nodes)}').create_client(service_type, name)
    assert ros.spin_until(lambda: world.publish() or client.service_is_ready(), 5.0)
    future = client.call_async(service_type.Request(**fields))
    assert ros.spin_until(lambda: world.publish() or future.done(), 5.0)
    return future.result()


def run(ros, world, node, seconds=None, until=None, check=None, limit=60.0):
    """Step the world and the executor until `until()` holds (or `seconds` pass)."""
    import time
    deadline = time.monotonic() + (seconds if seconds is not None else limit)
    while time.monotonic() < deadline:
        world.publish()
        for _ in range(3):
            ros.executor.spin_once(timeout_sec=0.005)
        if check:
            check()
        if until is not None and until():
            return True
    return until is None


def no_target_is_a_known_obstacle(node):
    def check():
        if node.run.target is not None:
            assert node.run.map.states[node.run.target] != OBSTACLE, \
                f'move into known obstacle {node.run.target}'
    return check


@pytest.mark.slow
@pytest.mark.parametrize('policy', ['dqn+safety', 'dqn-rollout', 'warnsdorff-bt',
                                    'warnsdorff-learned', 'known-tour', 'known-tour-ties'])
def test_every_kind_of_planner_covers_a_small_grid_world_without_entering_an_obstacle(ros, policy):
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[2, 2:4] = True
    obstacles[4, 0] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, autostart=True, policy=policy)
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               check=no_target_is_a_known_obstacle(node), limit=90.0), node.run.reason
    counts = node.run.map.counts(node.run.robot)
    assert node.run.reason == 'complete'
    assert counts['covered_cells'] == 33 == counts['reachable_known_cells']
    assert not any(obstacles[cell] for cell in world.cells_entered)
    assert not any(obstacles[cell] for cell in node.run.counters.path)


@pytest.mark.slow
def test_a_planner_that_raises_in_some_decisions_still_covers_and_says_so_in_diagnostics(ros):
    # A planner bug or a solver error on a real map: the node neither dies nor stops. The
    # failed decisions take the safety layer's move, and /diagnostics counts them at WARN.
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[2, 2:4] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, autostart=True, policy='warnsdorff-bt')
    diagnostics = []
    ros.node('diagnostics_listener').create_subscription(
        DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    policy_act, decisions = node.run.policy.act, []

    def every_third_fails(known, robot, budget_left):  # the real planner, made to fail
        decisions.append(robot)
        if len(decisions) % 3 == 0:
            raise ValueError('no tour through the known cells')
        return policy_act(known, robot, budget_left)
    node.run.policy.act = every_third_fails  # type: ignore[method-assign]
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               check=no_target_is_a_known_obstacle(node), limit=90.0), node.run.reason
    assert node.run.reason == 'complete'
    assert node.run.policy_failures == len(decisions) // 3 >= 5
    assert not any(obstacles[cell] for cell in world.cells_entered)

    def coverage_status():
        return [status for array in diagnostics for status in array.status
                if status.name == 'ccpp_planner: coverage']
    assert ros.spin_until(lambda: any(
        status.level == DiagnosticStatus.WARN and 'the planner failed in' in status.message
        for status in coverage_status()), 5.0)
    values = {value.key: value.value for value in coverage_status()[-1].values}
    assert values['decisions the planner failed'] == str(node.run.policy_failures)


@pytest.mark.slow
def test_a_planner_that_plans_ahead_has_its_plans_made_in_a_worker_process_and_covers(ros):
    # The v4 network's tour is planned while the robot drives, in a process of its own, so the
    # control loop never waits on it.
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[2, 2:4] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, autostart=True, policy='dqn+safety', model_path='ccpp_v4_tour.pt')
    assert node.plan_worker is not None
    plans = []
    submit = node.plan_worker.submit

    def counted(*args, **kwargs):
        plans.append(args[1:3])  # (map, cell)
        return submit(*args, **kwargs)
    node.plan_worker.submit = counted  # type: ignore[method-assign]
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               check=no_target_is_a_known_obstacle(node), limit=90.0), node.run.reason
    assert node.run.reason == 'complete' and len(plans) >= 3
    assert all(cell in node.run.counters.path for _, cell in plans)
    still = planner(ros, policy='dqn+safety', model_path='ccpp_v4_tour.pt', plan_ahead=False)
    assert still.plan_worker is None


@pytest.mark.slow
def test_a_plan_worker_killed_mid_run_is_reported_restarted_and_the_run_still_covers(ros):
    # The worker process dies (killed, out of memory): the node says so, in its log and in
    # /diagnostics, the policy plans in the decision until a fresh worker is ready, and the
    # diagnostics say OK again once it is.
    obstacles = np.zeros((4, 5), dtype=bool)
    obstacles[2, 1:3] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, rows=4, cols=5, autostart=True, policy='known-tour')
    diagnostics = []
    ros.node('diagnostics_listener').create_subscription(
        DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    worker = node.plan_worker
    assert worker is not None and worker.pid is not None

    def plan_worker_status():
        return [status for array in diagnostics for status in array.status
                if status.name == 'ccpp_planner: plan worker']
    assert run(ros, world, node, until=lambda: node.run.counters.moves_made >= 5
               and plan_worker_status(), limit=30.0)
    assert all(status.level == DiagnosticStatus.OK for status in plan_worker_status())
    os.kill(worker.pid, signal.SIGKILL)
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               check=no_target_is_a_known_obstacle(node), limit=90.0), node.run.reason
    assert node.run.reason == 'complete'
    assert worker.failure is not None and 'died' in worker.failure
    assert node.run.worker_failure == worker.failure
    assert ros.spin_until(lambda: any(status.level == DiagnosticStatus.WARN
                                      and 'died' in status.message
                                      for status in plan_worker_status()), 5.0)
    assert ros.spin_until(lambda: worker.pid is not None and plan_worker_status()[-1].level
                          == DiagnosticStatus.OK, 30.0), worker.failure
    assert 'restarted after 1 death' in plan_worker_status()[-1].message
    assert worker.deaths == 1


@pytest.mark.slow
def test_keep_out_zones_of_the_parameters_and_of_a_mask_are_never_entered_nor_owed(ros):
    obstacles = np.zeros((6, 6), dtype=bool)
    world = GridWorld(ros, obstacles, start=(0, 0))
    mask = OccupancyGrid()
    mask.header.frame_id = 'odom'
    mask.info.resolution, mask.info.width, mask.info.height = 0.25, 12, 12  # finer than cells
    mask.info.origin.orientation.w = 1.0
    cells = np.zeros((12, 12), dtype=np.int8)
    cells[1, 9] = 100  # x 2.25..2.5, y 0.25..0.5: coverage cell (5, 4), odom row 0 at +y
    mask.data = cells.ravel().tolist()
    publisher = ros.node('mask_server').create_publisher(OccupancyGrid, 'keepout_mask', LATCHED)
    publisher.publish(mask)
    # x 1.1..1.4, y 1.1..1.4: coverage cell (3, 2).
    node = planner(ros, autostart=True, keepout_zones='[[[1.1, 1.1], [1.4, 1.1], [1.4, 1.4], '
                   '[1.1, 1.4]]]', keepout_mask_topic='keepout_mask')
    maps = []
    ros.node('map_listener').create_subscription(OccupancyGrid, 'coverage_map', maps.append,
                                                 LATCHED)
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               limit=90.0), node.run.reason
    assert node.run.reason == 'complete'
    forbidden = {(3, 2), (5, 4)}
    assert set(zip(*np.nonzero(node.run.map.keepout))) == forbidden
    assert not forbidden & world.cells_entered
    counts = node.run.map.counts(node.run.robot)
    assert counts['covered_cells'] == 34 == counts['reachable_known_cells']
    ros.spin_until(lambda: maps and maps[-1].data.count(99) == 2, 5.0)
    assert maps[-1].data.count(99) == 2  # drawn apart from obstacles (100)


def test_the_lifecycle_services_configure_activate_deactivate_and_clean_up_the_planner(ros):
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros, autostart=True, activate_on_start=False)
    client = ros.node('lifecycle_client')
    change = client.create_client(ChangeState, '/planner_node/change_state')
    get = client.create_client(GetState, '/planner_node/get_state')
    assert change.wait_for_service(timeout_sec=5.0) and get.wait_for_service(timeout_sec=5.0)

    def transition(kind):
        future = change.call_async(ChangeState.Request(transition=Transition(id=kind)))
        assert ros.spin_until(future.done, 5.0)
        return future.result().success

    def state():
        future = get.call_async(GetState.Request())
        assert ros.spin_until(future.done, 5.0)
        return future.result().current_state.id

    assert state() == State.PRIMARY_STATE_UNCONFIGURED and node.run is None
    assert transition(Transition.TRANSITION_CONFIGURE)
    assert state() == State.PRIMARY_STATE_INACTIVE and node.run is not None
    run(ros, world, node, seconds=1.0)  # inactive: odometry and grids are not even read
    assert not world.commands and node.run.robot is None
    assert transition(Transition.TRANSITION_ACTIVATE) and state() == State.PRIMARY_STATE_ACTIVE
    assert run(ros, world, node, until=lambda: node.run.counters.moves_made >= 2, limit=30.0)
    assert any(c[0] > 0.0 for c in world.commands)
    assert transition(Transition.TRANSITION_DEACTIVATE)
    assert state() == State.PRIMARY_STATE_INACTIVE
    run(ros, world, node, seconds=0.3)
    stopped_at = len(world.commands)
    assert world.commands[-1] == (0.0, 0.0), 'deactivate sends a zero Twist last'
    run(ros, world, node, seconds=1.0)
    assert len(world.commands) == stopped_at, 'an inactive planner commands nothing'
    assert transition(Transition.TRANSITION_CLEANUP)
    assert state() == State.PRIMARY_STATE_UNCONFIGURED and node.run is None
    assert transition(Transition.TRANSITION_CONFIGURE)  # and it can be configured again
    assert node.run is not None and node.run.counters.moves_made == 0


def test_a_prior_map_in_the_map_frame_bounds_the_area_and_one_in_another_frame_is_refused(ros):
    node = planner(ros, prior_map_topic='prior_map')
    publisher = ros.node('map_server').create_publisher(OccupancyGrid, 'prior_map', LATCHED)
    prior = OccupancyGrid()
    prior.header.frame_id = 'map'  # not map_frame (odom): refused, with the reason
    prior.info.resolution, prior.info.width, prior.info.height = 0.1, 25, 30  # 2.5 x 3 m
    prior.info.origin.orientation.w = 1.0
    cells = np.zeros((30, 25), dtype=np.int8)
    cells[0, 0] = 100  # x, y 0..0.1: a corner of coverage cell (5, 0), row 0 at +y
    prior.data = cells.ravel().tolist()
    publisher.publish(prior)
    assert ros.spin_until(lambda: node.rejections.total > 0, 5.0)
    assert 'prior map: wrong frame' in node.rejections.counts
    prior.header.frame_id = 'odom'
    publisher.publish(prior)
    assert ros.spin_until(lambda: node.run.map.prior_outside.any(), 5.0)
    # The any-part rule: the cell with one occupied corner is out, and so is every cell off
    # the prior (the map is 6 x 6 cells of 0.5 m, 3 x 3 m; x beyond 2.5 m is column 5).
    outside = node.run.map.prior_outside
    assert outside[5, 0] and outside[:, 5].all() and outside.sum() == 1 + 6


def test_an_unknown_policy_stops_the_node_naming_the_planners_it_runs(ros):
    with pytest.raises(PolicyChoiceError) as error:
        planner(ros, policy='offline')  # the benchmark's reference needs the true map
    assert 'warnsdorff-bt' in str(error.value) and 'dqn+safety' in str(error.value)
    assert 'dqn-thesis' not in str(error.value)


def test_a_missing_tie_rule_stops_the_node_naming_the_file(ros, tmp_path):
    with pytest.raises(TieRuleError, match='no_rule.json'):
        planner(ros, policy='warnsdorff-learned', tie_rule_path=str(tmp_path / 'no_rule.json'))


@pytest.mark.slow
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000))
def test_a_known_obstacle_is_never_the_target_of_a_move(seed):
    from conftest import RosHarness
    rng = np.random.default_rng(seed)
    obstacles = rng.random((5, 5)) < 0.25
    obstacles[0, 0] = False
    ros = RosHarness()
    try:
        world = GridWorld(ros, obstacles, start=(0, 0))
        node = planner(ros, rows=5, cols=5, autostart=True, budget=12)
        assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
                   check=no_target_is_a_known_obstacle(node), limit=25.0), node.run.reason
        assert not any(obstacles[cell] for cell in world.cells_entered)
    finally:
        ros.close()


def test_stale_odometry_stops_the_robot_and_fresh_data_resumes(ros):
    # The timeout itself is checked to the tick with a given clock in test_coverage_run.py.
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros, autostart=True)
    assert run(ros, world, node, until=lambda: any(v for v, _ in world.commands[-1:]))
    world.publishing_odometry = False
    assert run(ros, world, node, until=lambda: node.run.state == RunState.STOPPED, limit=3.0)
    assert 'odometry stale' in node.run.reason
    assert ros.spin_until(lambda: world.commands[-1] == (0.0, 0.0), 1.0)
    moving_commands = len(world.commands)
    run(ros, world, node, seconds=0.3)
    assert all(c == (0.0, 0.0) for c in world.commands[moving_commands:])
    world.publishing_odometry = True
    assert run(ros, world, node, until=lambda: node.run.state == RunState.COVERING, limit=3.0)


def test_odometry_that_lags_holds_the_robot_still_and_fresh_odometry_drives_it_on(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    world.lag = 0.2  # older than odom_hold_age (0.08 s), younger than odom_timeout (0.5 s)
    node = planner(ros, autostart=True)
    assert run(ros, world, node, until=lambda: node.run.target is not None, limit=10.0)
    run(ros, world, node, seconds=2.0)
    assert node.run.state == RunState.COVERING and node.run.target is not None  # held, kept
    assert world.commands and set(world.commands) == {(0.0, 0.0)}
    assert world.cells_entered == {(0, 0)}  # every Twist was a zero one, in the start cell
    assert node.run.odometry_holds > 50  # 2 s at 50 Hz, counted for /diagnostics
    world.lag = 0.0
    assert run(ros, world, node, until=lambda: node.run.counters.moves_made >= 2, limit=30.0)
    assert world.robot_cell() != (0, 0)


def still_robot_with_a_grid_publisher(ros, odom_timeout):
    """Return (world, node, stamp, grids): a still robot, odometry and grids stopped.

    The robot is at (0, 0) with an obstacle 1 m ahead; the world stops publishing once the node
    has a pose, and the node's map is cleared. `stamp(offset)` is the newest odometry stamp plus
    `offset` seconds; `grids` publishes perception grids.
    """
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[0, 2] = True  # in view of the start cell (0, 0), 1 m ahead
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, odom_timeout=odom_timeout, max_stamp_skew=5.0)  # active, not covering
    assert run(ros, world, node, until=lambda: node.poses.newest is not None, limit=5.0)
    world.publishing_odometry = world.publishing_grids = False
    ros.spin_for(0.2)
    node.run.map.clear(keep_obstacles=False)
    newest = node.poses.newest

    def stamp(offset):
        return (Time(nanoseconds=int(newest * 1e9)) + Duration(seconds=offset)).to_msg()
    grids = world.node.create_publisher(OccupancyGrid, 'perception/occupancy_grid', 10)
    return world, node, stamp, grids


def test_a_grid_waits_for_the_odometry_of_its_stamp_and_one_stamped_far_ahead_is_dropped(ros):
    # Odometry stops at stamp t (the robot is still). Two grids stamped t + 50 ms are held, not
    # fused at the pose of t; odometry at t + 100 ms fuses them, at the pose interpolated at their
    # stamp. A grid stamped 3 s after the newest odometry (more than odom_timeout) is dropped at
    # once, named: held, a clock that runs ahead would push the good grids out of the queue.
    world, node, stamp, grids = still_robot_with_a_grid_publisher(ros, odom_timeout=2.0)
    for _ in range(2):  # seen twice: mark_after is 2
        grids.publish(world.sensor_grid(stamp(0.05)))
        assert ros.spin_until(lambda: len(node.held) == _ + 1, 2.0)
    grids.publish(world.sensor_grid(stamp(3.0)))
    assert ros.spin_until(lambda: node.rejections.counts.get(
        'grid: no odometry at its stamp') == 1, 2.0)
    assert len(node.held) == 2 and (node.run.map.states != OBSTACLE).all()
    world.odom_publisher.publish(world.odometry(stamp(0.1)))
    assert ros.spin_until(lambda: not node.held, 2.0)
    assert node.run.map.states[0, 2] == OBSTACLE
    assert node.rejections.counts == {'grid: no odometry at its stamp': 1}


@pytest.mark.parametrize('odom_timeout, placed', [(0.5, True), (0.3, False)])
def test_slow_odometry_places_grids_across_its_gaps_up_to_odom_timeout(ros, odom_timeout, placed):
    # Odometry at about 3 Hz: poses 0.35 s apart, two grids stamped in between. Within
    # odom_timeout the grids are placed at the pose interpolated there; across a longer gap
    # where the robot was is not known, and each grid is dropped, named.
    world, node, stamp, grids = still_robot_with_a_grid_publisher(ros, odom_timeout)
    newest = node.poses.newest
    world.odom_publisher.publish(world.odometry(stamp(0.35)))
    assert ros.spin_until(lambda: node.poses.newest > newest, 2.0)
    for _ in range(2):  # seen twice: mark_after is 2
        grids.publish(world.sensor_grid(stamp(0.15 + 0.05 * _)))
    dropped = 'grid: no odometry at its stamp'
    if placed:
        assert ros.spin_until(lambda: node.run.map.states[0, 2] == OBSTACLE, 2.0)
        assert dropped not in node.rejections.counts
    else:
        assert ros.spin_until(lambda: node.rejections.counts.get(dropped) == 2, 2.0)
        assert (node.run.map.states != OBSTACLE).all()


def no_free_cell_is_a_known_obstacle(node, obstacles):
    def check():
        false = (node.run.map.states == OBSTACLE) & ~obstacles
        assert not false.any(), f'free cells taken for obstacles: {np.argwhere(false).tolist()}'
    return check


@pytest.mark.slow
def test_a_grid_that_arrives_before_the_odometry_of_its_stamp_is_placed_where_it_was_seen(ros):
    # The odometry filter lags the camera pipeline: each grid arrives 60 ms before the pose it
    # was seen from, while the robot turns at up to 6 rad/s. Placed at the last pose received,
    # a turning robot's grid smears obstacles into free cells. The node holds the grid until
    # odometry reaches its stamp and places it at the pose interpolated there.
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[2, 2:4] = True
    obstacles[4, 0] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    world.odometry_lag = 0.06  # younger than odom_hold_age (0.08 s): the robot still drives
    node = planner(ros, autostart=True, policy='warnsdorff-bt')
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               check=no_free_cell_is_a_known_obstacle(node, obstacles), limit=90.0), \
        node.run.reason
    counts = node.run.map.counts(node.run.robot)
    assert node.run.reason == 'complete'
    assert counts['covered_cells'] == 33 == counts['reachable_known_cells']


def test_stale_perception_stops_the_robot(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros, autostart=True)
    run(ros, world, node, seconds=0.3)
    world.publishing_grids = False
    assert run(ros, world, node, until=lambda: node.run.state == RunState.STOPPED, limit=3.0)
    assert 'perception stale' in node.run.reason
    assert ros.spin_until(lambda: world.commands[-1] == (0.0, 0.0), 1.0)


def test_a_restarted_node_resumes_the_saved_map_path_and_counters(ros, tmp_path):
    state_file = tmp_path / 'run.npz'
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[3, 3] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, autostart=True, state_file=str(state_file))
    assert run(ros, world, node, until=lambda: node.run.counters.moves_made >= 5)
    saved_states = node.run.map.states.copy()
    saved_path = list(node.run.counters.path)
    saved_moves = node.run.counters.moves_made
    ros.executor.remove_node(node)
    ros.nodes.remove(node)
    node.destroy_node()  # saves on shutdown
    assert state_file.is_file()
    again = planner(ros, state_file=str(state_file), resume=True)
    assert (again.run.map.states == saved_states).all()
    assert again.run.counters.path == saved_path
    assert again.run.counters.moves_made == saved_moves
    assert again.run.state == RunState.PAUSED  # resumed runs wait, paused, for a resume request


def test_an_obstacle_appearing_in_the_target_cell_stops_the_move(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros, autostart=True)
    assert run(ros, world, node, until=lambda: node.run.target is not None and any(
        v > 0 for v, _ in world.commands[-1:]))
    target = node.run.target
    world.obstacles[target] = True
    assert run(ros, world, node, until=lambda: node.run.target != target, limit=3.0)
    assert node.run.map.states[target] == OBSTACLE
    run(ros, world, node, seconds=1.0, check=no_target_is_a_known_obstacle(node))
    assert target not in world.cells_entered


def test_services_start_pause_resume_and_reset_the_run(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros)
    statuses = []
    ros.node('status_listener').create_subscription(CoverageStatus, 'coverage_status',
                                                    statuses.append, LATCHED)
    run(ros, world, node, seconds=0.2)
    assert node.run.state == RunState.IDLE
    assert call(ros, world, StartCoverage, 'start_coverage', budget=40).success
    # The control timer may already have started the first move: the budget is what was set.
    assert node.run.state == RunState.COVERING and node.run.counters.budget == 40
    run(ros, world, node, until=lambda: node.run.counters.moves_made >= 2)
    assert call(ros, world, PauseCoverage, 'pause_coverage', pause=True).success
    assert node.run.state == RunState.PAUSED
    assert ros.spin_until(lambda: world.commands[-1] == (0.0, 0.0), 1.0)
    assert not call(ros, world, PauseCoverage, 'pause_coverage', pause=True).success
    assert call(ros, world, PauseCoverage, 'pause_coverage', pause=False).success
    assert node.run.state == RunState.COVERING
    result = call(ros, world, ResetCoverage, 'reset_coverage', keep_obstacles=False)
    assert result.success and node.run.state == RunState.IDLE
    assert node.run.counters.moves_made == 0
    assert ros.spin_until(lambda: statuses and statuses[-1].state == CoverageStatus.STATE_IDLE)


def test_a_missing_or_corrupt_model_file_stops_start_up_naming_the_file(ros, tmp_path):
    with pytest.raises(PolicyFileError, match='nowhere.pt does not exist'):
        planner(ros, model_path=str(tmp_path / 'nowhere.pt'))
    corrupt = tmp_path / 'corrupt.pt'
    corrupt.write_bytes(b'\x00' * 64)
    shipped = Path(__file__).resolve().parents[1] / 'models' / 'ccpp_dqn.json'
    (tmp_path / 'corrupt.json').write_text(shipped.read_text())
    with pytest.raises(PolicyFileError, match='corrupt.pt is not a readable TorchScript'):
        planner(ros, model_path=str(corrupt))


def send_until_each_is_dropped(ros, world, node, publisher, make_messages):
    """Publish (reason, message) pairs one a step until the planner dropped each for its reason."""
    expected = {reason for reason, _ in make_messages()}
    sent = [0]

    def send_one():  # one at a time: the planner's queue keeps the last five
        world.publish()
        messages = make_messages()
        publisher.publish(messages[sent[0] % len(messages)][1])
        sent[0] += 1

    assert run(ros, world, node, until=lambda: (
        send_one() or expected <= set(node.rejections.counts)), limit=10.0), (
        node.rejections.counts)
    run(ros, world, node, seconds=1.0)


def bad_grids(world, stamp):
    """Return (reason, grid) pairs, each grid invalid in one way."""
    def grid(**changes):
        message = world.sensor_grid(stamp)
        for field, value in changes.items():
            target, name = (message.info, field) if field != 'frame_id' else (
                message.header, 'frame_id')
            setattr(target, name, value)
        return message
    far = world.node.get_clock().now().to_msg()
    far.sec -= 86400
    short = grid()
    short.data = short.data[:-1]
    large = grid(width=40, height=40)  # more than the test's max_grid_cells of 700
    large.data = [0] * 1600
    rotated = grid()
    rotated.info.origin.orientation.z, rotated.info.origin.orientation.w = 0.7071, 0.7071
    return [('grid: data length', short),
            ('grid: too large', large),
            ('grid: rotated', rotated),
            ('grid: resolution', grid(resolution=0.0)),
            ('grid: resolution', grid(resolution=-0.1)),
            ('grid: resolution', grid(resolution=float('nan'))),
            ('grid: empty', grid(width=0)),
            ('grid: wrong frame', grid(frame_id='map')),
            ('grid: stamp off the clock', world.sensor_grid(far))]


def test_invalid_grids_are_dropped_counted_and_never_count_as_fresh_perception(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    world.publishing_grids = False
    node = planner(ros, autostart=True, max_grid_cells=700)  # the world's grids have 676 cells
    diagnostics = []
    ros.node('diagnostics_listener').create_subscription(
        DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    bad = world.node.create_publisher(OccupancyGrid, 'perception/occupancy_grid', 10)
    send_until_each_is_dropped(ros, world, node, bad, lambda: bad_grids(
        world, world.node.get_clock().now().to_msg()))
    assert node.run.state == RunState.STOPPED and 'perception stale (none)' in node.run.reason
    assert all(command == (0.0, 0.0) for command in world.commands), 'it moved on garbage'
    assert ros.spin_until(lambda: any(
        value.key == 'dropped: grid: wrong frame' for array in diagnostics
        for status in array.status for value in status.values), 5.0)


def bad_odometry(world):
    """Return (reason, Odometry) pairs, each message invalid in one way."""
    def odometry(position=None, orientation=None, frame='odom', day_off=False):
        message = Odometry()
        stamp = world.node.get_clock().now().to_msg()
        stamp.sec -= 86400 if day_off else 0
        message.header.stamp, message.header.frame_id = stamp, frame
        position = position or (world.x, world.y)
        message.pose.pose.position.x, message.pose.pose.position.y = position
        (message.pose.pose.orientation.x, message.pose.pose.orientation.y,
         message.pose.pose.orientation.z, message.pose.pose.orientation.w) = (
            orientation or (0.0, 0.0, 0.0, 1.0))
        return message
    nan, inf = float('nan'), float('inf')
    spinning = odometry()
    spinning.twist.twist.angular.z = nan
    return [('odometry: not finite', odometry(position=(nan, 0.25))),
            ('odometry: not finite', spinning),
            ('odometry: not finite', odometry(position=(inf, 0.25))),
            ('odometry: quaternion', odometry(orientation=(0.0, 0.0, 0.0, 0.0))),
            ('odometry: quaternion', odometry(orientation=(nan, 0.0, 0.0, 1.0))),
            ('odometry: quaternion', odometry(orientation=(0.0, 0.0, 0.0, 3.0))),
            ('odometry: wrong frame', odometry(frame='map')),
            ('odometry: stamp off the clock', odometry(day_off=True))]


def test_invalid_odometry_is_dropped_counted_and_never_moves_the_robot(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    world.publishing_odometry = False
    node = planner(ros, autostart=True)
    bad = world.node.create_publisher(Odometry, '/odom', 50)
    send_until_each_is_dropped(ros, world, node, bad, lambda: bad_odometry(world))
    assert node.run.state == RunState.STOPPED and 'odometry stale (none)' in node.run.reason
    assert node.run.robot is None, 'no cell was taken from invalid odometry'
    assert all(command == (0.0, 0.0) for command in world.commands)


finite = st.floats(-1e3, 1e3)
anything = st.one_of(finite, st.sampled_from([float('nan'), float('inf'), -float('inf'), 0.0]))


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(width=st.integers(0, 60), height=st.integers(0, 60), resolution=anything,
       extra=st.integers(-3, 3), frame=st.sampled_from(['base_link', 'map', '']),
       skew=st.sampled_from([0.0, 0.5, 5.0, -86400.0]), x=anything, y=anything,
       q=st.tuples(anything, anything, anything, anything),
       odom_frame=st.sampled_from(['odom', 'map']))
def test_arbitrary_inputs_never_raise_and_only_valid_ones_can_move_the_robot(
        width, height, resolution, extra, frame, skew, x, y, q, odom_frame):
    from conftest import RosHarness
    ros = RosHarness()
    try:
        node = planner(ros, autostart=True)
        sender = ros.node('fuzzer')
        commands = []
        sender.create_subscription(Twist, 'cmd_vel', lambda t: commands.append(
            (t.linear.x, t.angular.z)), 50)
        grids = sender.create_publisher(OccupancyGrid, 'perception/occupancy_grid', 10)
        odometry = sender.create_publisher(Odometry, '/odom', 10)
        stamp = sender.get_clock().now()
        for _ in range(5):
            stamp_msg = ((stamp + Duration(seconds=skew)) if skew > -1000 else Time(
                seconds=1)).to_msg()
            message = Odometry()
            message.header.stamp, message.header.frame_id = stamp_msg, odom_frame
            message.pose.pose.position.x, message.pose.pose.position.y = x, y
            o = message.pose.pose.orientation
            o.x, o.y, o.z, o.w = q
            odometry.publish(message)
            grid = OccupancyGrid()
            grid.header.stamp, grid.header.frame_id = stamp_msg, frame
            grid.info.width, grid.info.height, grid.info.resolution = width, height, resolution
            grid.info.origin.orientation.w = 1.0
            grid.data = [0] * max(0, width * height + extra)
            grids.publish(grid)
            ros.spin_for(0.05)
        ros.spin_for(0.3)
        moving = [c for c in commands if c != (0.0, 0.0)]
        if moving:
            assert node.run.last_odometry is not None and node.run.last_perception is not None
        assert all(np.isfinite(c).all() for c in commands)
    finally:
        ros.close()


def test_a_resumed_run_waits_paused_even_with_autostart(ros, tmp_path):
    state_file = tmp_path / 'run.npz'
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros, autostart=True, state_file=str(state_file))
    assert run(ros, world, node, until=lambda: node.run.counters.moves_made >= 2)
    ros.executor.remove_node(node)
    ros.nodes.remove(node)
    node.destroy_node()
    again = planner(ros, state_file=str(state_file), resume=True, autostart=True)
    run(ros, world, again, seconds=0.3)  # what the first node sent before it stopped arrives
    commands = len(world.commands)
    run(ros, world, again, seconds=1.0)
    assert again.run.state == RunState.PAUSED
    assert all(c == (0.0, 0.0) for c in world.commands[commands:])


def test_the_status_at_start_up_is_neither_complete_nor_at_full_coverage(ros):
    world = GridWorld(ros, np.zeros((6, 6), dtype=bool), start=(0, 0))
    node = planner(ros)
    statuses = []
    ros.node('status_listener').create_subscription(CoverageStatus, 'coverage_status',
                                                    statuses.append, LATCHED)
    run(ros, world, node, seconds=1.0)
    assert len(statuses) >= 5
    assert all(not s.complete and s.coverage_ratio < 1.0 for s in statuses)
    assert statuses[-1].frontier_cells > 0
