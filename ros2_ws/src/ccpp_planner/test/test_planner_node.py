"""planner_node on real rclpy executors: safety, staleness, resume, dynamic obstacles, services."""

from pathlib import Path
import sys

from ccpp_msgs.msg import CoverageStatus
from ccpp_msgs.srv import PauseCoverage, ResetCoverage, StartCoverage
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ccpp_planner.dqn.policy_file import PolicyFileError
from ccpp_planner.game.grid import OBSTACLE
from ccpp_planner.planner_node import PlannerNode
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
@pytest.mark.parametrize('lookahead', [False, True])
def test_shipped_model_covers_a_small_grid_world_without_entering_an_obstacle(ros, lookahead):
    obstacles = np.zeros((6, 6), dtype=bool)
    obstacles[2, 2:4] = True
    obstacles[4, 0] = True
    world = GridWorld(ros, obstacles, start=(0, 0))
    node = planner(ros, autostart=True, lookahead=lookahead)
    assert run(ros, world, node, until=lambda: node.run.state == RunState.DONE,
               check=no_target_is_a_known_obstacle(node), limit=90.0), node.run.reason
    counts = node.run.map.counts(node.run.robot)
    assert node.run.reason == 'complete'
    assert counts['covered_cells'] == 33 == counts['reachable_known_cells']
    assert not any(obstacles[cell] for cell in world.cells_entered)
    assert not any(obstacles[cell] for cell in node.run.counters.path)


@pytest.mark.slow
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
