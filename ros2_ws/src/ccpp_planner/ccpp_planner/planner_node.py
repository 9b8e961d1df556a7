"""planner_node: the coverage planner on a robot, ROS wiring only.

Converts odometry and perception grids (OccupancyGrid in base_link) for the coverage run
(ccpp_planner.runtime.coverage_run), which owns every decision and safety rule; calls it at the
control rate and publishes the Twist it returns on cmd_vel; publishes the run's status, map and
path; serves start, pause and reset; saves the run atomically so that it can be resumed.
"""

from collections import deque
from dataclasses import replace
import math
from pathlib import Path
from typing import Deque, Optional, Set, Tuple

from ccpp_msgs.msg import CoverageStatus
from ccpp_msgs.srv import PauseCoverage, ResetCoverage, StartCoverage
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path as PathMessage
import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ccpp_common.cdr import CdrError
from ccpp_common.lifecycle import ManagedNode
from ccpp_common.node_main import run_node
from ccpp_common.ros_parameters import apply_parameter_changes, declare_parameters
from ccpp_planner.dqn.policy_file import PolicyFileError
from ccpp_planner.game.grid import FREE, OBSTACLE, to_occupancy_rows, UNKNOWN, VISITED
from ccpp_planner.parameters import PlannerParameters
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.registry import make_policy, POLICIES, takes_model, takes_rule
from ccpp_planner.runtime.coverage_map import CoverageMap, Pose2D
from ccpp_planner.runtime.coverage_run import CoverageRun, RunLimits, RunState, STOP, Velocity
from ccpp_planner.runtime.grid_cdr import GridView, read_occupancy_grid
from ccpp_planner.runtime.inputs import (grid_problem, grid_yaw, InputLimits,
                                         KeepoutZonesError, odometry_problem,
                                         parse_keepout_zones, Problem, Rejections)
from ccpp_planner.runtime.motion import MotionLimits
from ccpp_planner.runtime.plan_worker import PlanWorker, start_plan_worker
from ccpp_planner.runtime.pose_history import PoseHistory

# OccupancyGrid values of the published coverage map.
MAP_VALUES = {UNKNOWN: -1, FREE: 0, OBSTACLE: 100, VISITED: 30}
KEEPOUT_VALUE = 99  # keep-out and not-lawn cells in coverage_map: outside, not obstacles (100)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# Grids stamped after the newest odometry wait for it, as tf2's message filter holds a message
# until its transform arrives: for odom_timeout at most (odometry that late stops the robot), and
# no more than this many (at 15 Hz, 3 s of grids).
HELD_GRIDS = 45


def yaw_of(orientation) -> float:
    """Return the yaw of a geometry_msgs Quaternion."""
    q = orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def run_limits(p: PlannerParameters) -> RunLimits:
    return RunLimits(odom_timeout=p.odom_timeout, odom_hold_age=p.odom_hold_age,
                     perception_timeout=p.perception_timeout,
                     look_timeout=p.look_timeout, move_timeout=p.move_timeout,
                     stall_timeout=p.stall_timeout, blocked_clear_views=p.blocked_clear_views,
                     grid_crop_radius=p.grid_crop_radius)


def input_limits(p: PlannerParameters) -> InputLimits:
    return InputLimits(base_frame=p.base_frame, odom_frame=p.map_frame,
                       max_grid_cells=p.max_grid_cells, max_stamp_skew=p.max_stamp_skew,
                       quaternion_tolerance=p.quaternion_tolerance)


def seconds(stamp) -> float:
    """Return a builtin_interfaces Time in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def xyz(vector) -> tuple:
    return vector.x, vector.y, vector.z


def xyzw(quaternion) -> tuple:
    return quaternion.x, quaternion.y, quaternion.z, quaternion.w


def motion_limits(p: PlannerParameters) -> MotionLimits:
    return MotionLimits(max_linear=p.max_linear, max_angular=p.max_angular,
                        linear_gain=p.linear_gain, angular_gain=p.angular_gain,
                        heading_tolerance=p.heading_tolerance,
                        position_tolerance=p.position_tolerance)


# dqn-thesis plays only 10 x 10 maps; every other registered planner runs on any area.
NODE_POLICIES = tuple(name for name in POLICIES if name != 'dqn-thesis')


class PolicyChoiceError(ValueError):
    """The `policy` parameter names no planner the node runs."""


class PlannerNode(ManagedNode):
    """Coverage planner: converts messages for the coverage run and publishes what it decides."""

    def make_policy(self, p: PlannerParameters) -> Policy:
        """Build the `policy` parameter's planner; a bad name or model stops the node, named."""
        if p.policy not in NODE_POLICIES:
            raise PolicyChoiceError(f'policy {p.policy!r} is not a planner this node runs; '
                                    f'choose one of: {", ".join(NODE_POLICIES)}')
        options = {}
        if takes_model(p.policy) and p.model_path:
            options['model'] = Path(p.model_path)
        if takes_rule(p.policy) and p.tie_rule_path:
            options['rule'] = Path(p.tie_rule_path)
        # A missing, corrupt or incompatible model stops the node here, naming the file.
        policy = make_policy(p.policy, **options)
        own = getattr(policy, 'own', policy)
        self.model_path = getattr(own, 'model_path', '')
        self.get_logger().info(f'planner: {p.policy}'
                               + (f' ({self.model_path})' if self.model_path else ''))
        return policy

    CONFIGURATION_ERRORS = (PolicyFileError, PolicyChoiceError, KeepoutZonesError, ValueError,
                            OSError)  # TieRuleError is a ValueError

    def __init__(self, **kwargs) -> None:
        super().__init__('planner_node', **kwargs)
        self.params = declare_parameters(self, PlannerParameters)
        self.run: Optional[CoverageRun] = None
        self.cmd_publisher = None
        self.plan_worker: Optional[PlanWorker] = None
        apply_parameter_changes(self, PlannerParameters, lambda: self.params, self.apply)
        if self.params.activate_on_start:
            self.start_now()

    # Lifecycle (ccpp_common.lifecycle) ---------------------------------------------------------
    def activated(self) -> None:
        self.publish_outputs()

    def deactivated(self) -> None:
        """Stop the robot (a zero Twist); nothing is processed until activated again."""
        self.publish_velocity(STOP)
        self.held.clear()  # grids seen before the pause are not fused after it
        self.save()

    def cleaned_up(self) -> None:
        self.run, self.cmd_publisher = None, None
        self.stop_plan_worker()

    def stop_plan_worker(self) -> None:
        if self.plan_worker is not None:
            # wait=True: the pool's manager thread closes its pipe before the interpreter exits.
            # With wait=False, Python 3.11's exit hook could still write to that closed pipe and
            # print a traceback on SIGINT (seen in a fresh-clone CI run).
            self.plan_worker.shutdown(wait=True, cancel_futures=True)
            self.plan_worker = None

    def configure(self) -> None:
        """Load the policy, build the run, make every publisher, subscription and timer."""
        p = self.params
        policy = self.make_policy(p)
        coverage_map = CoverageMap(p.map_rows, p.map_cols, p.cell_size, p.map_origin_x,
                                   p.map_origin_y, p.clear_after, mark_after=p.mark_after,
                                   obstacle_range=p.obstacle_range, lawn_only=p.lawn_only)
        # Keep-out zones: the polygons of the parameters file and nav2's keepout mask, together.
        self.keepout_polygons = coverage_map.forbidden_by_polygons(
            parse_keepout_zones(p.keepout_zones))
        self.keepout_mask = np.zeros_like(self.keepout_polygons)
        if p.plan_ahead and policy.plans_ahead_on((p.map_rows, p.map_cols)):
            self.plan_worker = start_plan_worker()
            self.get_logger().info('plans ahead in a worker process while the robot drives')
        self.run = CoverageRun(coverage_map, policy, p.budget, run_limits(p), motion_limits(p),
                               self.plan_worker)
        resumed = p.resume and p.state_file and Path(p.state_file).is_file()
        if resumed:
            self.run.load(Path(p.state_file))
            self.get_logger().info(f'resumed {p.state_file}: {self.run.counters.moves_made} '
                                   f'moves, {len(self.run.counters.path)} path cells; paused')
        self.run.keep_out(self.keepout_polygons)
        # A pose is interpolated across any gap in odometry up to odom_timeout: odometry at
        # 2-5 Hz (some filters, a slow wheel driver) drives the robot, so its grids are placed
        # too. tf2's buffer interpolates across any gap; odometry that stopped for longer
        # than odom_timeout stopped the robot, and where it was in between is not known.
        self.poses = PoseHistory(p.pose_history, gap=p.odom_timeout)
        self.held: Deque[Tuple[float, bytes, str]] = deque()  # (stamp, grid, kind)
        # Grids are placed by TF (map_frame <- base_frame at the grid's stamp) where tf2_ros is
        # installed, else by the odometry history. tf2_ros has no PyPI wheel: the TF branch
        # runs on a ROS 2 install only.
        self.tf_buffer = None
        try:
            import tf2_ros
            self.tf_buffer = tf2_ros.Buffer()
            self.tf_listener = tf2_ros.TransformListener(self.tf_buffer, self)
        except ImportError:
            pass
        self.get_logger().info('grids placed by ' + (
            f'TF ({p.map_frame} <- {p.base_frame})' if self.tf_buffer is not None
            else 'the odometry history (tf2_ros is not installed)'))
        self.input_limits = input_limits(p)
        self.rejections = Rejections()
        self.last_save = self.now()

        make = self.make
        self.cmd_publisher = make(self.create_publisher(
            TwistStamped if p.enable_stamped_cmd_vel else Twist, p.cmd_vel_topic, COMMANDS))
        self.status_publisher = make(self.create_publisher(CoverageStatus, 'coverage_status',
                                                           LATCHED))
        self.map_publisher = make(self.create_publisher(OccupancyGrid, 'coverage_map', LATCHED))
        self.path_publisher = make(self.create_publisher(PathMessage, 'coverage_path', LATCHED))
        self.diagnostics_publisher = make(self.create_publisher(DiagnosticArray, '/diagnostics',
                                                                10))
        make(self.create_subscription(Odometry, p.odom_topic, self.on_odometry, 50))
        make(self.create_subscription(
            OccupancyGrid, p.grid_topic, self.on_grid,
            QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE), raw=True))
        if p.lawn_only:
            make(self.create_subscription(
                OccupancyGrid, p.lawn_grid_topic, self.on_lawn_grid,
                QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE), raw=True))
        # The area's bounds are taken while configured, active or not: they arrive latched once.
        if p.prior_map_topic:
            make(self.create_subscription(OccupancyGrid, p.prior_map_topic, self.on_prior_map,
                                          LATCHED, raw=True))
        if p.keepout_mask_topic:
            make(self.create_subscription(OccupancyGrid, p.keepout_mask_topic,
                                          self.on_keepout_mask, LATCHED, raw=True))
        make(self.create_service(StartCoverage, 'start_coverage', self.on_start))
        make(self.create_service(PauseCoverage, 'pause_coverage', self.on_pause))
        make(self.create_service(ResetCoverage, 'reset_coverage', self.on_reset))
        make(self.create_timer(1.0 / p.control_rate, self.control))
        make(self.create_timer(1.0 / p.status_rate, self.publish_outputs))
        if p.autostart and not resumed:
            self.run.start()

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def apply(self, params: PlannerParameters, changed: Set[str]) -> None:
        """Put parameters changed at run time in force (the read-only ones cannot change)."""
        self.params = params
        if self.run is None:  # not configured: on_configure reads them
            return
        self.run.limits = run_limits(params)
        self.run.controller.limits = motion_limits(params)
        self.run.map.clear_after = params.clear_after
        self.run.map.mark_after = params.mark_after
        self.run.map.obstacle_range = params.obstacle_range
        self.input_limits = input_limits(params)
        self.poses.span, self.poses.gap = params.pose_history, params.odom_timeout
        if 'budget' in changed:
            self.run.counters.budget = params.budget
        self.get_logger().info(f'parameters changed: {", ".join(sorted(changed))}')

    # Inputs --------------------------------------------------------------------------------
    def reject(self, problem: Problem) -> None:
        """Drop a message: count it under its reason and log it (throttled, with the count)."""
        count = self.rejections.add(problem)
        self.get_logger().warning(f'dropped: {problem.reason}: {problem.detail} ({count} '
                                  'so far)', throttle_duration_sec=2.0)

    def on_odometry(self, odometry: Odometry) -> None:
        if not self.active:
            return
        pose, twist = odometry.pose.pose, odometry.twist.twist
        stamp = seconds(odometry.header.stamp)
        problem = odometry_problem(odometry.header.frame_id, xyz(pose.position),
                                   xyzw(pose.orientation), xyz(twist.linear), xyz(twist.angular),
                                   stamp, self.now(), self.input_limits)
        if problem:
            return self.reject(problem)
        planar = Pose2D(pose.position.x, pose.position.y, yaw_of(pose.orientation))
        self.poses.add(stamp, planar)
        self.run.odometry(planar, self.now(), stamp)
        self.release_held()

    def tf_pose(self, stamp: float) -> Optional[Pose2D]:
        """Return base_frame's planar pose in map_frame at `stamp` from TF, or None."""
        if self.tf_buffer is None:
            return None
        from rclpy.time import Time
        try:
            t = self.tf_buffer.lookup_transform(
                self.params.map_frame, self.params.base_frame,
                Time(nanoseconds=int(stamp * 1e9))).transform
        except Exception:  # tf2's lookup, connectivity and extrapolation errors
            return None
        return Pose2D(t.translation.x, t.translation.y, yaw_of(t.rotation))

    def grid_cells(self, raw: bytes, kind: str, limits: InputLimits) -> Optional[GridView]:
        """Return a valid serialized grid, read in place, or None (dropped and counted)."""
        try:
            grid = read_occupancy_grid(raw)
        except CdrError as error:
            self.reject(Problem(f'{kind}: undecodable', str(error)))
            return None
        problem = grid_problem(grid.frame_id, grid.width, grid.height, grid.resolution,
                               len(grid.data), grid.origin, grid.orientation, grid.stamp,
                               self.now(), limits, kind)
        if problem:
            self.reject(problem)
            return None
        return grid

    def on_grid(self, raw: bytes) -> None:
        self.place_grid(raw, 'grid')

    def on_lawn_grid(self, raw: bytes) -> None:
        self.place_grid(raw, 'lawn grid')

    def place_grid(self, raw: bytes, kind: str) -> None:
        """Fuse a valid base_frame grid at the pose of its stamp; hold it if that is to come."""
        if not self.active:
            return
        # Raw bytes: the size is checked before any cell is copied (a huge grid costs nothing).
        grid = self.grid_cells(raw, kind, replace(self.input_limits,
                                                  base_frame=self.params.base_frame))
        if grid is None:
            return
        pose = self.tf_pose(grid.stamp)
        if pose is None:
            pose = self.poses.at(grid.stamp)
        if pose is None and self.poses.ahead(grid.stamp):
            newest, wait = self.poses.newest, self.params.odom_timeout
            if newest is None or grid.stamp - newest <= wait:
                return self.hold(grid.stamp, raw, kind)
            # Odometry that far behind stops the robot anyway; held, such grids (a clock ahead)
            # would push the good ones out of the queue.
            return self.reject(Problem(
                f'{kind}: no odometry at its stamp',
                f'stamped {grid.stamp - newest:.2f} s after the newest odometry (more than '
                f'odom_timeout, {wait} s)'))
        if pose is None:
            return self.reject(Problem(
                f'{kind}: no odometry at its stamp',
                'no odometry on both sides of the grid stamp within odom_timeout '
                f'({self.poses.gap} s)'))
        cells = np.frombuffer(grid.data, dtype=np.int8).reshape(grid.height, grid.width)
        if kind == 'grid':
            self.run.perception(cells, grid.resolution, grid.origin[:2], pose, self.now())
        else:
            self.run.lawn(cells, grid.resolution, grid.origin[:2], pose)

    def hold(self, stamp: float, raw: bytes, kind: str) -> None:
        """Keep a grid stamped after the newest odometry until odometry reaches its stamp."""
        self.held.append((stamp, raw, kind))
        expired = self.now() - self.params.odom_timeout
        while self.held and (len(self.held) > HELD_GRIDS or self.held[0][0] < expired):
            _, _, oldest_kind = self.held.popleft()
            self.reject(Problem(f'{oldest_kind}: no odometry at its stamp',
                                'odometry has not reached its stamp within odom_timeout '
                                f'({self.params.odom_timeout} s)'))

    def release_held(self) -> None:
        """Place the held grids that odometry now reaches, oldest first."""
        if not self.held or self.poses.ahead(self.held[0][0]):
            return
        ready = [entry for entry in self.held if not self.poses.ahead(entry[0])]
        self.held = deque(entry for entry in self.held if self.poses.ahead(entry[0]))
        for _, raw, kind in ready:
            self.place_grid(raw, kind)

    def map_frame_grid(self, raw: bytes, kind: str) -> Optional[Tuple[np.ndarray, GridView]]:
        """Return the cells and header of a valid latched grid in map_frame, or None.

        A latched map is old by nature: its stamp is not checked; it may be rotated by a yaw.
        """
        grid = self.grid_cells(raw, kind, replace(
            self.input_limits, base_frame=self.params.map_frame, max_stamp_skew=float('inf'),
            yaw_allowed=True))
        if grid is None:
            return None
        return np.frombuffer(grid.data, dtype=np.int8).reshape(grid.height, grid.width), grid

    def on_prior_map(self, raw: bytes) -> None:
        found = self.map_frame_grid(raw, 'prior map')
        if found is None:
            return
        cells, grid = found
        self.run.bound_by_prior(cells, grid.resolution, grid.origin[:2],
                                grid_yaw(grid.orientation))
        self.get_logger().info(f'prior map: {int((~self.run.map.prior_outside).sum())} cells '
                               'inside the area')

    def on_keepout_mask(self, raw: bytes) -> None:
        found = self.map_frame_grid(raw, 'keep-out mask')
        if found is None:
            return
        cells, grid = found
        self.keepout_mask = self.run.map.forbidden_by_mask(
            cells, grid.resolution, grid.origin[:2], grid_yaw(grid.orientation))
        self.run.keep_out(self.keepout_polygons | self.keepout_mask)
        self.get_logger().info(f'keep-out mask: {int(self.keepout_mask.sum())} cells forbidden')
        self.publish_outputs()

    # Services ------------------------------------------------------------------------------
    def on_start(self, request, response):
        if not self.active:
            response.success, response.message = False, 'planner_node is inactive: activate it'
            return response
        response.success, response.message = self.run.start(int(request.budget))
        self.publish_outputs()
        return response

    def on_pause(self, request, response):
        response.success, response.message = (self.run.pause() if request.pause
                                              else self.run.resume())
        if response.success and request.pause:
            self.publish_velocity(STOP)
        self.publish_outputs()
        return response

    def on_reset(self, request, response):
        self.run.reset(request.keep_obstacles, self.params.budget)
        self.publish_velocity(STOP)
        response.success, response.message = True, 'coverage map, path and counters cleared'
        self.publish_outputs()
        return response

    # Control -------------------------------------------------------------------------------
    def publish_velocity(self, velocity: Velocity) -> None:
        if self.cmd_publisher is None:
            return
        twist = Twist()
        twist.linear.x, twist.angular.z = velocity.linear, velocity.angular
        if self.params.enable_stamped_cmd_vel:
            stamped = TwistStamped(twist=twist)
            stamped.header.stamp = self.get_clock().now().to_msg()
            stamped.header.frame_id = self.params.base_frame
            self.cmd_publisher.publish(stamped)
        else:
            self.cmd_publisher.publish(twist)

    def control(self) -> None:
        if not self.active:
            return
        decision = self.run.control(self.now())
        for event in decision.events:
            log = self.get_logger()
            if event.level == 'error':
                log.error(event.text, throttle_duration_sec=2.0)
            elif event.level == 'warning':
                log.warning(event.text, throttle_duration_sec=2.0)
            else:
                log.info(event.text)
        if decision.velocity is not None:
            self.publish_velocity(decision.velocity)
        if decision.run_ended or (decision.velocity is not None
                                  and self.now() - self.last_save >= self.params.save_period):
            self.save()

    def save(self) -> None:
        if self.run is None:
            return
        if self.params.state_file:
            try:
                self.run.save(Path(self.params.state_file))
            except OSError as error:
                self.get_logger().error(f'cannot save the run to {self.params.state_file}: '
                                        f'{error}')
        self.last_save = self.now()

    # Outputs -------------------------------------------------------------------------------
    def publish_outputs(self) -> None:
        if self.run is None:
            return
        status = CoverageStatus(**self.run.status())
        stamp = self.get_clock().now().to_msg()
        status.header.stamp = stamp
        status.header.frame_id = self.params.map_frame
        self.status_publisher.publish(status)
        self.map_publisher.publish(self.map_message(stamp))
        self.path_publisher.publish(self.path_message(stamp))
        self.diagnostics_publisher.publish(self.diagnostics(stamp, status))

    def map_message(self, stamp) -> OccupancyGrid:
        m = self.run.map
        grid = OccupancyGrid()
        grid.header.stamp, grid.header.frame_id = stamp, self.params.map_frame
        grid.info.resolution = float(m.cell_size)
        grid.info.width, grid.info.height = m.cols, m.rows
        grid.info.origin.position.x, grid.info.origin.position.y = m.origin_x, m.origin_y
        grid.info.origin.orientation.w = 1.0
        lookup = np.full(256, -1, dtype=np.int8)
        for state, value in MAP_VALUES.items():
            lookup[state] = value
        values = lookup[m.states]
        values[m.keepout | m.not_lawn] = KEEPOUT_VALUE
        grid.data = to_occupancy_rows(values).ravel().tolist()
        return grid

    def path_message(self, stamp) -> PathMessage:
        path = PathMessage()
        path.header.stamp, path.header.frame_id = stamp, self.params.map_frame
        for cell in self.run.counters.path:
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = self.run.map.centre_of(cell)
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        return path

    def diagnostics(self, stamp, status: CoverageStatus) -> DiagnosticArray:
        state = RunState(status.state)
        failures = self.run.policy_failures
        level = DiagnosticStatus.WARN if state == RunState.STOPPED or failures else (
            DiagnosticStatus.OK)
        message = f'{state.name.lower()} {status.reason}'.strip() + (
            f'; the planner failed in {failures} decisions (the fallback moved)' if failures
            else '')
        entry = DiagnosticStatus(level=level, name='ccpp_planner: coverage',
                                 hardware_id='ccpp', message=message)
        entry.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('coverage_ratio', f'{status.coverage_ratio:.3f}'), ('complete', status.complete),
            ('frontier_cells', status.frontier_cells), ('moves_made', status.moves_made),
            ('budget_left', status.budget_left), ('policy', self.params.policy),
            ('model', str(self.model_path)),
            ('control ticks held on old odometry', self.run.odometry_holds),
            ('decisions the planner failed', failures))]
        inputs = DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.rejections.total else DiagnosticStatus.OK,
            name='ccpp_planner: inputs', hardware_id='ccpp',
            message=f'{self.rejections.total} messages dropped' if self.rejections.total
            else 'every message valid')
        inputs.values = [KeyValue(key=f'dropped: {reason}', value=str(count))
                         for reason, count in sorted(self.rejections.counts.items())]
        array = DiagnosticArray()
        array.header.stamp = stamp
        array.status = [entry, inputs]
        worker = self.plan_worker
        if worker is not None:
            # OK while a process plans ahead, a restarted one too; WARN while the decision plans.
            status = DiagnosticStatus(name='ccpp_planner: plan worker', hardware_id='ccpp')
            if worker.pid is not None:
                status.level = DiagnosticStatus.OK
                status.message = f'planning ahead (pid {worker.pid})' + (
                    f', restarted after {worker.deaths} death{"s" if worker.deaths > 1 else ""}'
                    if worker.deaths else '')
            else:
                status.level = DiagnosticStatus.WARN
                status.message = f'{worker.failure}: planning in the decision' + (
                    ' until it is restarted' if worker.restarting else '')
            status.values = [KeyValue(key='deaths', value=str(worker.deaths)),
                             KeyValue(key='restarts left', value=str(worker.restarts_left))]
            array.status.append(status)
        return array

    def destroy_node(self) -> None:
        try:
            if self.context.ok() and self.active:
                self.publish_velocity(STOP)
            self.save()
        finally:
            self.stop_plan_worker()
            super().destroy_node()


def main(args=None) -> None:
    # planner_node handles SIGINT itself, so that destroy_node still sends the zero Twist.
    run_node(PlannerNode, 'planner_node', args,
             fatal_errors=(PolicyFileError, PolicyChoiceError, KeepoutZonesError),
             own_sigint=True)


if __name__ == '__main__':
    main()
