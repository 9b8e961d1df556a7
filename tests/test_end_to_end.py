"""The suite end to end, each node its own process (the installed executables), own ROS domain."""

import math
import os
from pathlib import Path
import subprocess
import time

from ccpp_msgs.msg import CoverageStatus
from ccpp_msgs.srv import DropObstacle
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ccpp_planner.game.grid import DOWN, LEFT, neighbour, RIGHT, UP
from ccpp_sim.closed_loop import executable, ros_arguments, start_nodes, stop_nodes
from ccpp_sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
SIM_BAG = ROOT / 'bags' / 'sim_run'
WORLD = ROOT / 'ros2_ws' / 'src' / 'ccpp_sim' / 'worlds' / 'small_garden.txt'
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
PLANNER = {'map_rows': 8, 'map_cols': 8, 'map_origin_x': 0.0, 'map_origin_y': 0.0,
           'autostart': True, 'budget': 120, 'max_linear': 1.0, 'max_angular': 3.0,
           'linear_gain': 4.0, 'angular_gain': 5.0}
# Twice as fast, where no obstacle appears in front of the robot while it drives.
FAST = dict(PLANNER, max_linear=2.0, max_angular=6.0, linear_gain=8.0, angular_gain=12.0)


def play(*arguments):
    return [executable_of('ccpp-play'), str(SIM_BAG), '--no-progress', *arguments]


def executable_of(name):
    path = ROOT / 'ros2_ws' / 'install' / 'ccpp_sim' / 'lib' / 'ccpp_sim' / name
    assert path.is_file(), f'{path} is not installed'
    return str(path)


@pytest.mark.slow
def test_recorded_run_played_into_perception_and_planner_maps_its_obstacles(
        ros_multiprocess, processes, tmp_path):
    # The bag's stamps are the recording's: its clock is played too, and the planner runs on it.
    for name, parameters in (('perception_node', {}),
                             ('planner_node', dict(PLANNER, use_sim_time=True))):
        processes.append(subprocess.Popen([executable(name)] + ros_arguments(parameters),
                                          stdout=open(tmp_path / f'{name}.log', 'w'),
                                          stderr=subprocess.STDOUT))
    maps, commands = [], []
    observer = ros_multiprocess.node('observer')
    observer.create_subscription(OccupancyGrid, 'coverage_map', maps.append, LATCHED)
    observer.create_subscription(Twist, 'cmd_vel', commands.append, 10)
    assert ros_multiprocess.spin_until(
        lambda: 'planner_node' in observer.get_node_names()
        and 'perception_node' in observer.get_node_names(), 15.0)
    player = subprocess.Popen(play('--topics', '/zed/zed_node/point_cloud/cloud_registered',
                                   '/odom', '--wait-for-subscribers', '15', '--clock'))
    processes.append(player)
    assert ros_multiprocess.spin_until(lambda: player.poll() is not None, 60.0)
    assert player.returncode == 0
    ros_multiprocess.spin_for(1.0)
    world = SimWorld.from_file(WORLD, 0.5)
    from ccpp_planner.game.grid import from_occupancy_rows
    grid = from_occupancy_rows(np.asarray(maps[-1].data, dtype=np.int8).reshape(8, 8))
    seen_obstacles = (grid == 100) & world.obstacles
    assert seen_obstacles.sum() >= 2, f'obstacles of the bag not in the map:\n{grid}'
    assert ((grid == 100) & ~world.obstacles).sum() <= 2, f'obstacles that are not there:\n{grid}'
    assert any(abs(c.linear.x) > 0 or abs(c.angular.z) > 0 for c in commands), 'no move'


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_closed_loop_covers_the_garden_and_never_enters_an_obstacle_even_a_dropped_one(
        ros_multiprocess, tmp_path):
    config = {'sim_node': {'world': str(WORLD)}, 'perception_node': {},
              'planner_node': dict(PLANNER, state_file=str(tmp_path / 'run.npz'))}
    nodes = start_nodes(config, tmp_path, dict(os.environ))
    try:
        world = SimWorld.from_file(WORLD, 0.5)
        observer = ros_multiprocess.node('observer')
        poses, statuses = [], []
        observer.create_subscription(Odometry, '/odom', lambda m: poses.append(
            (time.monotonic(), m.pose.pose.position.x, m.pose.pose.position.y,
             2 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w))), 50)
        observer.create_subscription(CoverageStatus, 'coverage_status', statuses.append, LATCHED)
        drop = observer.create_client(DropObstacle, 'sim/drop_obstacle')
        assert ros_multiprocess.spin_until(
            lambda: len(statuses) > 0 and statuses[-1].moves_made >= 12, 120.0)

        def two_cells_ahead():
            # A free cell two ahead of the robot: nearer, a box is inside the ZED's 0.3 m
            # minimum depth and no camera can see it. None while the robot faces a wall.
            _, x, y, yaw = poses[-1]
            move = (RIGHT, UP, LEFT, DOWN)[round(yaw / (math.pi / 2)) % 4]
            cell = neighbour(neighbour(world.cell_of(x, y), move), move)
            inside = 0 <= cell[0] < 8 and 0 <= cell[1] < 8
            return cell if inside and not world.obstacles[cell] else None

        assert ros_multiprocess.spin_until(lambda: two_cells_ahead() is not None, 60.0)
        dropped = two_cells_ahead()
        assert drop.wait_for_service(timeout_sec=5.0)
        x, y = world.centre_of(dropped)
        future = drop.call_async(DropObstacle.Request(x=x, y=y, size=0.34, height=0.8))
        assert ros_multiprocess.spin_until(future.done, 5.0) and future.result().success
        dropped_at = time.monotonic()
        world.obstacles[dropped] = True
        assert ros_multiprocess.spin_until(
            lambda: statuses[-1].state == CoverageStatus.STATE_DONE, 240.0), statuses[-1]
        final = statuses[-1]
        saved = np.load(tmp_path / 'run.npz')
        from ccpp_planner.game.coverage_game import reachable_cells
        from ccpp_planner.game.grid import VISITED
        reachable = reachable_cells(world.obstacles, world.cell_of(0.25, 0.25))
        covered = ((saved['states'] == VISITED) & reachable).sum() / reachable.sum()
        assert covered >= 0.95, (covered, final.reason)
        assert final.moves_made <= 120
        for stamp, x, y, _ in poses:
            cell = world.cell_of(x, y)
            original = SimWorld.from_file(WORLD, 0.5).obstacles
            assert not original[cell], f'the robot entered obstacle cell {cell}'
            if stamp > dropped_at + 0.5:
                assert cell != dropped, 'the robot entered the dropped obstacle'
    finally:
        codes = stop_nodes(nodes)
    assert codes['planner_node'] == 0, (tmp_path / 'planner_node.log').read_text()[-2000:]


def test_a_bag_played_at_ten_times_real_time_loses_no_reliable_message(ros_multiprocess,
                                                                       processes):
    received = {'/odom': 0, '/cmd_vel': 0}
    observer = ros_multiprocess.node('counter')
    observer.create_subscription(Odometry, '/odom', lambda m: received.__setitem__(
        '/odom', received['/odom'] + 1), QoSProfile(depth=1000))
    observer.create_subscription(Twist, '/cmd_vel', lambda m: received.__setitem__(
        '/cmd_vel', received['/cmd_vel'] + 1), QoSProfile(depth=1000))
    from rosbags.rosbag2 import Reader
    with Reader(SIM_BAG) as reader:
        recorded = {c.topic: c.msgcount for c in reader.connections}
    player = subprocess.Popen(play('--rate', '10', '--topics', '/odom', '/cmd_vel',
                                   '--wait-for-subscribers', '15'))
    processes.append(player)
    assert ros_multiprocess.spin_until(lambda: player.poll() is not None, 60.0)
    assert player.returncode == 0
    assert ros_multiprocess.spin_until(
        lambda: received == {t: recorded[t] for t in received}, 5.0), (received, recorded)


def test_playback_errors_name_the_bag_or_the_topic(tmp_path):
    broken = tmp_path / 'broken'
    broken.mkdir()
    (broken / 'metadata.yaml').write_text('rosbag2_bagfile_information: {version: 9}\n')
    result = subprocess.run([executable_of('ccpp-play'), str(broken), '--no-progress'],
                            capture_output=True, text=True, timeout=30)
    assert result.returncode == 1 and str(broken) in result.stderr
    cut = tmp_path / 'cut'
    cut.mkdir()
    (cut / 'metadata.yaml').write_text((SIM_BAG / 'metadata.yaml').read_text())
    data = (SIM_BAG / 'sim_run.mcap').read_bytes()
    (cut / 'sim_run.mcap').write_bytes(data[:len(data) // 3])
    result = subprocess.run([executable_of('ccpp-play'), str(cut), '--no-progress'],
                            capture_output=True, text=True, timeout=30)
    assert result.returncode == 1 and f'{cut}: cannot read the bag' in result.stderr
    result = subprocess.run([executable_of('ccpp-play'), str(SIM_BAG), '--no-progress',
                             '--topics', '/nothing'], capture_output=True, text=True, timeout=30)
    assert result.returncode == 1 and '/nothing' in result.stderr


@pytest.mark.parametrize('msgtype', ['ccpp_msgs/msg/NoSuchThing'])
def test_an_unknown_message_type_is_named_with_its_topic(msgtype):
    from ccpp_sim.play import BagError, message_class
    with pytest.raises(BagError, match='topic /x: unknown message type'):
        message_class('/x', msgtype)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_box_the_camera_cannot_see_is_pushed_against_for_no_longer_than_the_stall_time(
        ros_multiprocess, tmp_path):
    stall_timeout = 1.5
    config = {'sim_node': {'world': str(WORLD)}, 'perception_node': {},
              'planner_node': dict(PLANNER, stall_timeout=stall_timeout)}
    nodes = start_nodes(config, tmp_path, dict(os.environ))
    try:
        world = SimWorld.from_file(WORLD, 0.5)
        observer = ros_multiprocess.node('observer')
        pushing = {'since': None, 'longest': 0.0, 'commanded': 0.0}
        poses = []

        def on_command(twist):
            pushing['commanded'] = twist.linear.x

        def on_odometry(m):
            now = time.monotonic()
            poses.append((m.pose.pose.position.x, m.pose.pose.position.y,
                          2 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w)))
            held = pushing['commanded'] > 0.0 and m.twist.twist.linear.x == 0.0
            if held and pushing['since'] is None:
                pushing['since'] = now
            elif not held and pushing['since'] is not None:
                pushing['longest'] = max(pushing['longest'], now - pushing['since'])
                pushing['since'] = None

        observer.create_subscription(Twist, 'cmd_vel', on_command, 10)
        observer.create_subscription(Odometry, '/odom', on_odometry, 50)
        statuses = []
        observer.create_subscription(CoverageStatus, 'coverage_status', statuses.append, LATCHED)
        drop = observer.create_client(DropObstacle, 'sim/drop_obstacle')

        def cell_ahead():
            # The next cell while the robot drives straight along an axis into it.
            if pushing['commanded'] <= 0.2 or not poses:
                return None
            x, y, yaw = poses[-1]
            axis = round(yaw / (math.pi / 2)) % 4
            off_axis = yaw - axis * math.pi / 2
            if abs(math.atan2(math.sin(off_axis), math.cos(off_axis))) > 0.1:
                return None
            cell = neighbour(world.cell_of(x, y), (RIGHT, UP, LEFT, DOWN)[axis])
            inside = 0 <= cell[0] < 8 and 0 <= cell[1] < 8
            return cell if inside and not world.obstacles[cell] else None

        assert ros_multiprocess.spin_until(
            lambda: len(statuses) > 0 and statuses[-1].moves_made >= 3, 120.0)
        assert ros_multiprocess.spin_until(lambda: cell_ahead() is not None, 60.0)
        target = cell_ahead()
        x, y = world.centre_of(target)
        assert drop.wait_for_service(timeout_sec=5.0)
        future = drop.call_async(DropObstacle.Request(x=x, y=y, size=0.45, height=0.3))
        assert ros_multiprocess.spin_until(future.done, 5.0) and future.result().success
        ros_multiprocess.spin_for(15.0)  # the robot meets the box, stalls, and goes elsewhere
        assert pushing['since'] is None or time.monotonic() - pushing['since'] < stall_timeout
        print(f"longest push against the unseen box: {pushing['longest']:.2f} s")
        assert 0.0 < pushing['longest'] <= 2.0, pushing
    finally:
        codes = stop_nodes(nodes)
    assert codes['planner_node'] == 0, (tmp_path / 'planner_node.log').read_text()[-2000:]
    assert 'stalled' in (tmp_path / 'planner_node.log').read_text()


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_covering_lawn_only_never_drives_onto_the_patio_and_covers_the_lawn(
        ros_multiprocess, tmp_path):
    patio = WORLD.parent / 'patio_garden.txt'
    config = {'sim_node': {'world': str(patio)}, 'perception_node': {},
              'planner_node': dict(FAST, state_file=str(tmp_path / 'run.npz'),
                                   lawn_only=True)}
    nodes = start_nodes(config, tmp_path, dict(os.environ))
    try:
        world = SimWorld.from_file(patio, 0.5)
        assert world.paving.sum() == 8
        observer = ros_multiprocess.node('observer')
        poses, statuses, maps = [], [], []
        observer.create_subscription(Odometry, '/odom', lambda m: poses.append(
            (m.pose.pose.position.x, m.pose.pose.position.y)), 50)
        observer.create_subscription(CoverageStatus, 'coverage_status', statuses.append, LATCHED)
        observer.create_subscription(OccupancyGrid, 'coverage_map', maps.append, LATCHED)
        assert ros_multiprocess.spin_until(
            lambda: statuses and statuses[-1].state == CoverageStatus.STATE_DONE, 300.0), \
            statuses[-1] if statuses else 'no status'
        from ccpp_planner.game.coverage_game import reachable_cells
        from ccpp_planner.game.grid import VISITED
        lawn = reachable_cells(world.obstacles | world.paving, world.cell_of(0.25, 0.25))
        saved = np.load(tmp_path / 'run.npz')
        covered = ((saved['states'] == VISITED) & lawn).sum() / lawn.sum()
        assert covered >= 0.95, (covered, statuses[-1].reason)
        entered = {world.cell_of(x, y) for x, y in poses} & set(zip(*np.nonzero(world.paving)))
        assert not entered, f'the robot drove onto the paving at {sorted(entered)}'
        # The coverage map shows the paving it saw as outside the area (99), as keep-out.
        from ccpp_planner.game.grid import from_occupancy_rows
        shown = from_occupancy_rows(np.array(maps[-1].data, dtype=np.int8).reshape(8, 8))
        seen_outside = shown == 99
        # (The ground at a tree's foot may be seen as not lawn too: it is an obstacle anyway.)
        assert seen_outside.sum() >= 4
        assert not (seen_outside & ~world.paving & ~world.obstacles).any(), shown
    finally:
        codes = stop_nodes(nodes)
    assert codes['planner_node'] == 0, (tmp_path / 'planner_node.log').read_text()[-2000:]


@pytest.mark.slow
def test_with_stamped_cmd_vel_the_planner_sends_twist_stamped_and_the_sim_follows_it(
        ros_multiprocess, tmp_path):
    config = {'sim_node': {'world': str(WORLD)}, 'perception_node': {},
              'planner_node': dict(PLANNER, enable_stamped_cmd_vel=True)}
    nodes = start_nodes(config, tmp_path, dict(os.environ))
    try:
        observer = ros_multiprocess.node('observer')
        commands, positions = [], []
        observer.create_subscription(TwistStamped, 'cmd_vel', commands.append, 10)
        observer.create_subscription(Odometry, '/odom', lambda m: positions.append(
            (m.pose.pose.position.x, m.pose.pose.position.y)), 50)

        def travelled():
            return max((math.dist(p, positions[0]) for p in positions), default=0.0)
        # The sim drives only on commands it follows: the robot travels two cells.
        assert ros_multiprocess.spin_until(lambda: travelled() >= 1.0, 120.0), \
            (tmp_path / 'sim_node.log').read_text()[-2000:]
        assert commands and all(c.header.frame_id == 'base_link' for c in commands)
        assert any(c.twist.linear.x > 0.0 for c in commands)
        assert all(c.header.stamp.sec > 0 for c in commands)
    finally:
        codes = stop_nodes(nodes)
    assert codes['planner_node'] == 0
    assert 'cmd_vel: following TwistStamped' in (tmp_path / 'sim_node.log').read_text()


def test_playback_streams_the_bag_from_the_offset_without_reading_it_whole():
    from ccpp_sim.play import BagStream
    bag = BagStream(SIM_BAG)
    messages = bag.messages(start_offset=3.0)
    assert iter(messages) is messages  # a generator: one message at a time
    first = next(messages)
    assert first[0] >= bag.start_ns + 3e9
    rest = sum(1 for _ in messages)
    assert 0 < 1 + rest < bag.count == sum(1 for _ in bag.messages())


@pytest.mark.slow
def test_the_playback_soak_makes_a_sim_bag_and_reports_flat_memory(tmp_path):
    from ccpp_sim.playback_soak import main as soak_main
    out = tmp_path / 'soak.json'
    assert soak_main(['--bag', str(tmp_path / 'bag'), '--size-gb', '0.06', '--rate', '0.2',
                      '--out', str(out)]) == 0
    import json
    report = json.loads(out.read_text())
    assert report['made']['clouds'] == 5 and report['bag_bytes'] > 0.06e9
    assert 'cloud_registered: 5 messages published' in report['played'][0]
    assert 0 < report['rss_start_mb'] <= report['rss_peak_mb'] < 1000
