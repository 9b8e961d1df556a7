"""planner_node: the coverage planner's ROS 2 adapter.

This first version holds the run state machine, publishes ccpp_msgs/CoverageStatus at a fixed rate
and serves the start / pause / reset services. Coverage-map fusion, DQN decisions and motion arrive
with the planner issue.
"""

from dataclasses import dataclass

from ccpp_msgs.msg import CoverageStatus
from ccpp_msgs.srv import PauseCoverage, ResetCoverage, StartCoverage
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ccpp_planner.node_parameters import declare_parameters, parameter


@dataclass
class PlannerParameters:
    """Parameters of planner_node; defaults in config/planner_node.yaml."""

    budget: int = parameter(150, 'movement budget of a run, in moves (cell steps)', 1, 1000000)
    status_rate: float = parameter(2.0, 'CoverageStatus publishing rate, in Hz', 0.1, 100.0)
    map_frame: str = parameter('odom', 'frame of the coverage map (REP-105 odom)')


STATUS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


class PlannerNode(Node):
    """Coverage planner: run state, status and services."""

    def __init__(self, **kwargs) -> None:
        super().__init__('planner_node', **kwargs)
        self.params = declare_parameters(self, PlannerParameters)
        self.state = CoverageStatus.STATE_IDLE
        self.reason = 'waiting for start'
        self.budget_left = self.params.budget
        self.status_publisher = self.create_publisher(CoverageStatus, 'coverage_status',
                                                      STATUS_QOS)
        self.create_service(StartCoverage, 'start_coverage', self.on_start)
        self.create_service(PauseCoverage, 'pause_coverage', self.on_pause)
        self.create_service(ResetCoverage, 'reset_coverage', self.on_reset)
        self.create_timer(1.0 / self.params.status_rate, self.publish_status)
        self.publish_status()

    def on_start(self, request: StartCoverage.Request,
                 response: StartCoverage.Response) -> StartCoverage.Response:
        if request.budget > 0:
            self.budget_left = request.budget
        self.state, self.reason = CoverageStatus.STATE_COVERING, ''
        response.success = True
        response.message = f'covering with a budget of {self.budget_left} moves'
        self.publish_status()
        return response

    def on_pause(self, request: PauseCoverage.Request,
                 response: PauseCoverage.Response) -> PauseCoverage.Response:
        if request.pause and self.state == CoverageStatus.STATE_COVERING:
            self.state, self.reason = CoverageStatus.STATE_PAUSED, 'paused by request'
        elif not request.pause and self.state == CoverageStatus.STATE_PAUSED:
            self.state, self.reason = CoverageStatus.STATE_COVERING, ''
        else:
            response.success = False
            response.message = 'nothing to pause' if request.pause else 'not paused'
            return response
        response.success = True
        response.message = 'paused' if request.pause else 'resumed'
        self.publish_status()
        return response

    def on_reset(self, request: ResetCoverage.Request,
                 response: ResetCoverage.Response) -> ResetCoverage.Response:
        self.state, self.reason = CoverageStatus.STATE_IDLE, 'reset'
        self.budget_left = self.params.budget
        response.success = True
        response.message = 'coverage map and counters cleared'
        self.publish_status()
        return response

    def publish_status(self) -> None:
        status = CoverageStatus(state=self.state, reason=self.reason,
                                budget_left=self.budget_left)
        status.header.stamp = self.get_clock().now().to_msg()
        status.header.frame_id = self.params.map_frame
        self.status_publisher.publish(status)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = PlannerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
