"""Recent odometry poses by stamp, so that a perception grid is placed where it was seen.

A grid is placed at the pose interpolated between the two odometry poses around its stamp, as
tf2's buffer does between two transforms; never at the nearest pose alone. While the robot
turns, a pose even 50 ms off moves what a grid shows 1.3 m away by a tenth of a metre or more,
and smears an obstacle into the free cell beside it. A grid stamped after the newest pose is not
placed yet (`ahead`): its odometry may still be on the way, and the caller holds the grid, as
tf2's message filter does, rather than extrapolate.
"""

from bisect import bisect_left, insort
from typing import List, Optional, Tuple

from ccpp_planner.runtime.coverage_map import Pose2D
from ccpp_planner.runtime.motion import wrap_angle


class PoseHistory:
    """The poses of the last `span` seconds of odometry stamps.

    `gap`: the longest time between two poses that a pose is interpolated across (odometry that
    stopped for longer than that leaves the time in between unknown). planner_node passes its
    `odom_timeout`.
    """

    def __init__(self, span: float, gap: float = 0.2) -> None:
        self.span, self.gap = span, gap
        self.poses: List[Tuple[float, Pose2D]] = []  # by stamp

    def add(self, stamp: float, pose: Pose2D) -> None:
        """Keep `pose` at `stamp`; forget poses older than `span` before the newest."""
        if self.poses and stamp < self.poses[-1][0]:  # out of order (two sources, a replay)
            insort(self.poses, (stamp, pose), key=lambda entry: entry[0])
        else:
            self.poses.append((stamp, pose))
        oldest = bisect_left(self.poses, self.poses[-1][0] - self.span, key=lambda e: e[0])
        del self.poses[:oldest]

    @property
    def newest(self) -> Optional[float]:
        """Return the stamp of the newest pose, or None before the first."""
        return self.poses[-1][0] if self.poses else None

    def ahead(self, stamp: float) -> bool:
        """Return whether `stamp` is later than every pose (or there is none): wait for one."""
        return not self.poses or stamp > self.poses[-1][0]

    def at(self, stamp: float) -> Optional[Pose2D]:
        """Return the pose at `stamp`, interpolated between the poses around it, or None.

        None when `stamp` is outside the history or the poses around it lie more than `gap`
        apart.
        """
        index = bisect_left(self.poses, stamp, key=lambda entry: entry[0])
        if index == len(self.poses):
            return None
        after_stamp, after = self.poses[index]
        if after_stamp == stamp:
            return after
        if index == 0:
            return None
        before_stamp, before = self.poses[index - 1]
        if after_stamp - before_stamp > self.gap:
            return None
        share = (stamp - before_stamp) / (after_stamp - before_stamp)
        turn = wrap_angle(after.yaw - before.yaw)
        return Pose2D(before.x + share * (after.x - before.x),
                      before.y + share * (after.y - before.y),
                      wrap_angle(before.yaw + share * turn))
