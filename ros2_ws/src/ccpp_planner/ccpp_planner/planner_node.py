"""planner_node: the coverage planner on a robot.

Fuses perception grids (OccupancyGrid in base_link) with odometry into the coverage map, asks the
TorchScript DQN behind the safety layer for each cell move, and drives it as Twist on cmd_vel:
rotate in place, then straight to the next cell centre. Stale odometry or perception stops the
robot; the map, path and counters are saved atomically and can be resumed after a restart.
"""

from collections import deque
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Deque, Optional, Tuple

from ccpp_msgs.msg import CoverageStatus
from ccpp_msgs.srv import PauseCoverage, ResetCoverage, StartCoverage
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path as PathMessage
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time

from ccpp_planner.baselines import make_policy
from ccpp_planner.coverage_game import FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.coverage_map import CoverageMap, Pose2D
from ccpp_planner.coverage_planner import CoveragePlanner, COVERING, DONE, IDLE, PAUSED, STOPPED
from ccpp_planner.dqn_model import PolicyFileError
from ccpp_planner.motion import MotionLimits, MoveController
from ccpp_planner.node_parameters import declare_parameters, parameter

STATE_NAMES = {IDLE: 'idle', COVERING: 'covering', PAUSED: 'paused', DONE: 'done',
               STOPPED: 'stopped'}
# OccupancyGrid values of the published coverage map.
MAP_VALUES = {UNKNOWN: -1, FREE: 0, OBSTACLE: 100, VISITED: 30}


@dataclass
class PlannerParameters:
    """Parameters of planner_node; defaults in config/planner_node.yaml."""

    budget: int = parameter(150, 'movement budget of a run, in moves (cell steps)', 1, 1000000)
    autostart: bool = parameter(False, 'start covering without waiting for start_coverage')
    model_path: str = parameter('', 'TorchScript policy; empty: the shipped ccpp model')
    lookahead: bool = parameter(False, 'decide by one step of rollout over the network '
                                '(dqn-rollout): fewer moves per cell on small areas, tens of ms '
                                'a decision on 10 x 10 cells, more on larger maps')
    cell_size: float = parameter(0.5, 'coverage cell edge (m), about the robot size', 0.05, 5.0)
    map_rows: int = parameter(40, 'coverage map rows (along odom y)', 1, 4000)
    map_cols: int = parameter(40, 'coverage map columns (along odom x)', 1, 4000)
    map_origin_x: float = parameter(-10.0, 'odom x of the map lower-left corner (m)',
                                    -1e6, 1e6)
    map_origin_y: float = parameter(-10.0, 'odom y of the map lower-left corner (m)',
                                    -1e6, 1e6)
    clear_after: int = parameter(3, 'free observations in a row that clear an obstacle', 1, 1000)
    map_frame: str = parameter('odom', 'frame of the coverage map and path (REP-105)')
    grid_topic: str = parameter('perception/occupancy_grid', 'perception grid input topic')
    odom_topic: str = parameter('/odom', 'nav_msgs/Odometry input topic')
    prior_map_topic: str = parameter('', 'optional OccupancyGrid bounding the area; empty: none')
    cmd_vel_topic: str = parameter('cmd_vel', 'geometry_msgs/Twist output topic')
    control_rate: float = parameter(20.0, 'Twist rate while covering (Hz)', 1.0, 200.0)
    status_rate: float = parameter(2.0, 'CoverageStatus, map and path rate (Hz)', 0.1, 50.0)
    odom_timeout: float = parameter(0.5, 'odometry older than this stops the robot (s)',
                                    0.01, 60.0)
    perception_timeout: float = parameter(1.0, 'a perception grid older than this stops the '
                                          'robot (s)', 0.01, 60.0)
    pose_history: float = parameter(5.0, 'odometry kept to place grids at their stamp (s)',
                                    0.1, 120.0)
    max_linear: float = parameter(0.4, 'largest forward speed (m/s)', 0.01, 5.0)
    max_angular: float = parameter(1.0, 'largest turn rate (rad/s)', 0.01, 10.0)
    linear_gain: float = parameter(1.5, 'forward speed per metre to the cell centre (1/s)',
                                   0.01, 100.0)
    angular_gain: float = parameter(2.5, 'turn rate per radian of heading error (1/s)',
                                    0.01, 100.0)
    heading_tolerance: float = parameter(0.08, 'heading error that ends a rotation (rad)',
                                         0.001, 1.0)
    position_tolerance: float = parameter(0.05, 'distance to the cell centre that ends a move '
                                          '(m)', 0.001, 1.0)
    look_timeout: float = parameter(2.0, 'a target cell still unknown this long after facing it '
                                    'is taken as blocked (s)', 0.1, 60.0)
    move_timeout: float = parameter(20.0, 'a move not finished after this long is given up and '
                                    'its target taken as blocked (s)', 0.5, 600.0)
    state_file: str = parameter('', 'file the run is saved to; empty: not saved')
    save_period: float = parameter(10.0, 'seconds between saves of the run', 0.1, 3600.0)
    resume: bool = parameter(False, 'continue the run saved in state_file')


LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def yaw_of(orientation) -> float:
    """Return the yaw of a geometry_msgs Quaternion."""
    q = orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class PlannerNode(Node):
    """Coverage planner: map fusion, DQN decisions, motion, safety, status and persistence."""

    def __init__(self, **kwargs) -> None:
        super().__init__('planner_node', **kwargs)
        p = self.params = declare_parameters(self, PlannerParameters)
        model = Path(p.model_path) if p.model_path else None
        # A missing, corrupt or incompatible model stops the node here, naming the file.
        policy = make_policy('dqn-rollout' if p.lookahead else 'dqn+safety', model=model)
        self.model_path = getattr(policy, 'own', policy).model_path
        coverage_map = CoverageMap(p.map_rows, p.map_cols, p.cell_size, p.map_origin_x,
                                   p.map_origin_y, p.clear_after)
        self.planner = CoveragePlanner(coverage_map, policy, p.budget)
        if p.resume and p.state_file and Path(p.state_file).is_file():
            self.planner.load(Path(p.state_file))
            self.get_logger().info(f'resumed {p.state_file}: {self.planner.counters.moves_made} '
                                   f'moves, {len(self.planner.counters.path)} path cells')
        self.controller = MoveController(MotionLimits(
            max_linear=p.max_linear, max_angular=p.max_angular, linear_gain=p.linear_gain,
            angular_gain=p.angular_gain,
            heading_tolerance=p.heading_tolerance, position_tolerance=p.position_tolerance))
        self.target: Optional[Tuple[int, int]] = None
        self.look_started: Optional[float] = None
        self.move_started = 0.0
        self.pose: Optional[Pose2D] = None
        self.poses: Deque[Tuple[float, Pose2D]] = deque()
        self.last_odom: Optional[float] = None
        self.last_grid: Optional[float] = None
        self.stop_reason = ''
        self.last_save = self.now()

        self.cmd_publisher = self.create_publisher(Twist, p.cmd_vel_topic, COMMANDS)
        self.status_publisher = self.create_publisher(CoverageStatus, 'coverage_status', LATCHED)
        self.map_publisher = self.create_publisher(OccupancyGrid, 'coverage_map', LATCHED)
        self.path_publisher = self.create_publisher(PathMessage, 'coverage_path', LATCHED)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Odometry, p.odom_topic, self.on_odometry, 50)
        self.create_subscription(OccupancyGrid, p.grid_topic, self.on_grid,
                                 QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE))
        if p.prior_map_topic:
            self.create_subscription(OccupancyGrid, p.prior_map_topic, self.on_prior_map, LATCHED)
        self.create_service(StartCoverage, 'start_coverage', self.on_start)
        self.create_service(PauseCoverage, 'pause_coverage', self.on_pause)
        self.create_service(ResetCoverage, 'reset_coverage', self.on_reset)
        self.create_timer(1.0 / p.control_rate, self.control)
        self.create_timer(1.0 / p.status_rate, self.publish_outputs)
        if p.autostart:
            self.planner.start()
        self.publish_outputs()

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # Inputs --------------------------------------------------------------------------------
    def on_odometry(self, odometry: Odometry) -> None:
        pose = odometry.pose.pose
        self.pose = Pose2D(pose.position.x, pose.position.y, yaw_of(pose.orientation))
        stamp = Time.from_msg(odometry.header.stamp).nanoseconds * 1e-9
        self.poses.append((stamp, self.pose))
        while self.poses and self.poses[0][0] < stamp - self.params.pose_history:
            self.poses.popleft()
        self.last_odom = self.now()
        cell = self.planner.map.cell_of(self.pose.x, self.pose.y)
        if self.planner.robot is None and cell is not None:
            self.planner.place_robot(cell)

    def pose_at(self, stamp: float) -> Optional[Pose2D]:
        """Return the odometry pose nearest to `stamp` (within 0.2 s), or None."""
        if not self.poses:
            return None
        stamps = np.array([s for s, _ in self.poses])
        index = int(np.argmin(np.abs(stamps - stamp)))
        return self.poses[index][1] if abs(stamps[index] - stamp) <= 0.2 else None

    def on_grid(self, grid: OccupancyGrid) -> None:
        stamp = Time.from_msg(grid.header.stamp).nanoseconds * 1e-9
        pose = self.pose_at(stamp)
        if pose is None:
            self.get_logger().warning('perception grid with no odometry near its stamp: dropped',
                                      throttle_duration_sec=5.0)
            return
        info = grid.info
        cells = np.asarray(grid.data, dtype=np.int8).reshape(info.height, info.width)
        self.planner.map.fuse_grid(cells, info.resolution,
                                   (info.origin.position.x, info.origin.position.y), pose)
        self.last_grid = self.now()

    def on_prior_map(self, prior: OccupancyGrid) -> None:
        info = prior.info
        cells = np.asarray(prior.data, dtype=np.int8).reshape(info.height, info.width)
        m = self.planner.map
        allowed = np.zeros((m.rows, m.cols), dtype=bool)
        for row in range(m.rows):
            for col in range(m.cols):
                x, y = m.centre_of((row, col))
                i = int((y - info.origin.position.y) / info.resolution)
                j = int((x - info.origin.position.x) / info.resolution)
                allowed[row, col] = (0 <= i < info.height and 0 <= j < info.width
                                     and cells[i, j] == 0)
        m.bound_by(allowed)

    # Services ------------------------------------------------------------------------------
    def on_start(self, request, response):
        if self.planner.state == DONE and self.planner.reason == 'complete':
            response.success, response.message = False, 'area already covered: reset first'
            return response
        self.planner.start(int(request.budget))
        response.success = True
        response.message = f'covering, {self.planner.counters.budget_left} moves of budget left'
        self.publish_outputs()
        return response

    def on_pause(self, request, response):
        state = self.planner.state
        if request.pause and state in (COVERING, STOPPED):
            self.planner.state, self.planner.reason = PAUSED, 'paused by request'
            self.target = None
            self.publish_stop()
        elif not request.pause and state == PAUSED:
            self.planner.start()
        else:
            response.success = False
            response.message = f'cannot {"pause" if request.pause else "resume"} while ' \
                               f'{STATE_NAMES[state]}'
            return response
        response.success, response.message = True, STATE_NAMES[self.planner.state]
        self.publish_outputs()
        return response

    def on_reset(self, request, response):
        self.planner.reset(request.keep_obstacles, self.params.budget)
        self.target = None
        self.publish_stop()
        response.success, response.message = True, 'coverage map, path and counters cleared'
        self.publish_outputs()
        return response

    # Control -------------------------------------------------------------------------------
    def publish_stop(self) -> None:
        self.cmd_publisher.publish(Twist())

    def stale_reason(self) -> str:
        now = self.now()
        p = self.params
        if self.last_odom is None or now - self.last_odom > p.odom_timeout:
            age = 'none' if self.last_odom is None else f'{now - self.last_odom:.2f} s old'
            return f'odometry stale ({age})'
        if self.last_grid is None or now - self.last_grid > p.perception_timeout:
            age = 'none' if self.last_grid is None else f'{now - self.last_grid:.2f} s old'
            return f'perception stale ({age})'
        return ''

    def control(self) -> None:
        planner = self.planner
        if planner.state == STOPPED:
            reason = self.stale_reason()
            if reason:
                planner.reason = reason
                self.publish_stop()
                return
            planner.start()
        if planner.state != COVERING:
            return
        reason = self.stale_reason()
        if reason:
            planner.state, planner.reason = STOPPED, reason
            self.publish_stop()
            self.get_logger().warning(f'stopped: {reason}', throttle_duration_sec=2.0)
            return
        if self.target is not None and planner.is_blocked(self.target):
            self.get_logger().info(f'obstacle in target cell {self.target}: stop, decide again')
            self.target = None
            self.publish_stop()
            return
        if self.target is None:
            self.target = planner.next_move()
            if self.target is None:
                self.publish_stop()
                self.save()
                return
            self.controller.start(planner.map.centre_of(self.target))
            self.look_started = None
            self.move_started = self.now()
        if self.now() - self.move_started > self.params.move_timeout:
            self.get_logger().warning(f'move to {self.target} timed out: taken as blocked')
            planner.map.states[self.target] = OBSTACLE
            self.target = None
            self.publish_stop()
            return
        linear, angular, arrived = self.controller.command(self.pose)
        if not arrived and not self.controller.rotating and (
                planner.map.states[self.target] == UNKNOWN):
            # Never drive blind: face the unknown target cell and wait for perception to see it.
            self.look_started = self.look_started or self.now()
            self.publish_stop()
            if self.now() - self.look_started > self.params.look_timeout:
                self.get_logger().info(f'target {self.target} stays unseen: taken as blocked')
                planner.map.states[self.target] = OBSTACLE
                self.target = None
            return
        if arrived:
            planner.arrive(self.target)
            self.target = None
            self.publish_stop()
        else:
            twist = Twist()
            twist.linear.x, twist.angular.z = float(linear), float(angular)
            self.cmd_publisher.publish(twist)
        if self.now() - self.last_save >= self.params.save_period:
            self.save()

    def save(self) -> None:
        if self.params.state_file:
            try:
                self.planner.save(Path(self.params.state_file))
            except OSError as error:
                self.get_logger().error(f'cannot save the run to {self.params.state_file}: '
                                        f'{error}')
        self.last_save = self.now()

    # Outputs -------------------------------------------------------------------------------
    def publish_outputs(self) -> None:
        planner = self.planner
        counts = planner.map.counts(planner.robot)
        status = CoverageStatus(state=planner.state, reason=planner.reason,
                                moves_made=planner.counters.moves_made,
                                revisits=planner.counters.revisits,
                                budget_left=planner.counters.budget_left, **counts)
        status.coverage_ratio = (counts['covered_cells'] / counts['reachable_known_cells']
                                 if counts['reachable_known_cells'] else 0.0)
        stamp = self.get_clock().now().to_msg()
        status.header.stamp = stamp
        status.header.frame_id = self.params.map_frame
        self.status_publisher.publish(status)
        self.map_publisher.publish(self.map_message(stamp))
        self.path_publisher.publish(self.path_message(stamp))
        self.diagnostics_publisher.publish(self.diagnostics(stamp, status))

    def map_message(self, stamp) -> OccupancyGrid:
        m = self.planner.map
        grid = OccupancyGrid()
        grid.header.stamp, grid.header.frame_id = stamp, self.params.map_frame
        grid.info.resolution = float(m.cell_size)
        grid.info.width, grid.info.height = m.cols, m.rows
        grid.info.origin.position.x, grid.info.origin.position.y = m.origin_x, m.origin_y
        grid.info.origin.orientation.w = 1.0
        lookup = np.full(256, -1, dtype=np.int8)
        for state, value in MAP_VALUES.items():
            lookup[state] = value
        grid.data = lookup[m.states].ravel().tolist()
        return grid

    def path_message(self, stamp) -> PathMessage:
        path = PathMessage()
        path.header.stamp, path.header.frame_id = stamp, self.params.map_frame
        for cell in self.planner.counters.path:
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = self.planner.map.centre_of(cell)
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        return path

    def diagnostics(self, stamp, status: CoverageStatus) -> DiagnosticArray:
        level = {STOPPED: DiagnosticStatus.WARN}.get(status.state, DiagnosticStatus.OK)
        entry = DiagnosticStatus(level=level, name='ccpp_planner: coverage',
                                 hardware_id='ccpp',
                                 message=f'{STATE_NAMES[status.state]} {status.reason}'.strip())
        entry.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('coverage_ratio', f'{status.coverage_ratio:.3f}'), ('moves_made', status.moves_made),
            ('budget_left', status.budget_left), ('model', str(self.model_path)))]
        array = DiagnosticArray()
        array.header.stamp = stamp
        array.status = [entry]
        return array

    def destroy_node(self) -> None:
        try:
            if self.context.ok():
                self.publish_stop()
            self.save()
        finally:
            super().destroy_node()


def main(args=None) -> None:
    # rclpy's own SIGINT handler would shut the context down before the zero Twist is sent;
    # without it, SIGINT raises KeyboardInterrupt in spin and destroy_node stops the robot.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = PlannerNode()
        rclpy.spin(node)
    except PolicyFileError as error:
        rclpy.logging.get_logger('planner_node').fatal(str(error))
        raise SystemExit(1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
