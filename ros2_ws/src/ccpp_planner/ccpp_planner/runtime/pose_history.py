"""Recent odometry poses by stamp, so that a perception grid is placed where it was seen."""

from collections import deque
from typing import Deque, Optional, Tuple

from ccpp_planner.runtime.coverage_map import Pose2D


class PoseHistory:
    """The poses of the last `span` seconds of odometry stamps."""

    def __init__(self, span: float, tolerance: float = 0.2) -> None:
        self.span, self.tolerance = span, tolerance
        self.poses: Deque[Tuple[float, Pose2D]] = deque()

    def add(self, stamp: float, pose: Pose2D) -> None:
        """Keep `pose` at `stamp`; forget poses older than `span` before it."""
        self.poses.append((stamp, pose))
        while self.poses and self.poses[0][0] < stamp - self.span:
            self.poses.popleft()

    def at(self, stamp: float) -> Optional[Pose2D]:
        """Return the pose nearest to `stamp` if one lies within `tolerance`, else None."""
        best = min(self.poses, key=lambda entry: abs(entry[0] - stamp), default=None)
        if best is None or abs(best[0] - stamp) > self.tolerance:
            return None
        return best[1]
