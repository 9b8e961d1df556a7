"""Drive one cell move on a differential drive: rotate in place to the heading, then go straight.

Closed loop on odometry: the controller is asked for a (linear, angular) command each control tick
from the current pose and the target cell centre, and says when the move is done.
"""

from dataclasses import dataclass
import math
from typing import Tuple

from ccpp_planner.runtime.coverage_map import Pose2D


@dataclass
class MotionLimits:
    """Speed limits, gains and tolerances of the move controller (SI units)."""

    max_linear: float = 0.4
    max_angular: float = 1.0
    linear_gain: float = 1.5
    angular_gain: float = 2.5
    heading_tolerance: float = 0.08
    position_tolerance: float = 0.05
    drive_heading_limit: float = 0.5


def wrap_angle(angle: float) -> float:
    """Return the angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


class MoveController:
    """Rotate-then-drive to a target point; `command` gives (v, w) and whether it arrived."""

    def __init__(self, limits: MotionLimits) -> None:
        self.limits = limits
        self.target = (0.0, 0.0)
        self.rotating = True

    def start(self, target: Tuple[float, float]) -> None:
        """Begin a move to `target` (odom x, y)."""
        self.target = target
        self.rotating = True

    def command(self, pose: Pose2D) -> Tuple[float, float, bool]:
        """Return (linear m/s, angular rad/s, arrived) for the current pose."""
        lim = self.limits
        dx, dy = self.target[0] - pose.x, self.target[1] - pose.y
        distance = math.hypot(dx, dy)
        if distance <= lim.position_tolerance:
            return 0.0, 0.0, True
        heading_error = wrap_angle(math.atan2(dy, dx) - pose.yaw)
        angular = max(-lim.max_angular, min(lim.max_angular, lim.angular_gain * heading_error))
        if self.rotating:
            if abs(heading_error) <= lim.heading_tolerance:
                self.rotating = False
            else:
                return 0.0, angular, False
        if abs(heading_error) > lim.drive_heading_limit:
            self.rotating = True
            return 0.0, angular, False
        along = distance * math.cos(heading_error)
        if along <= 0.0:  # overshot: turn back towards the centre
            self.rotating = True
            return 0.0, angular, False
        linear = min(lim.max_linear, lim.linear_gain * along)
        return linear, angular, False
