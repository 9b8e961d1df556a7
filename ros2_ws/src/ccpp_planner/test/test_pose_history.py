"""PoseHistory: the pose a grid was seen from, at its stamp, never a neighbour's pose."""

import math

import pytest

from ccpp_planner.runtime.coverage_map import Pose2D
from ccpp_planner.runtime.pose_history import PoseHistory


def history(*entries, span=5.0):
    poses = PoseHistory(span)
    for stamp, x, y, yaw in entries:
        poses.add(stamp, Pose2D(x, y, yaw))
    return poses


def test_a_stamp_between_two_poses_gets_the_pose_interpolated_between_them():
    poses = history((10.0, 0.0, 0.0, 0.0), (10.1, 1.0, 2.0, 1.0))
    pose = poses.at(10.025)
    assert (pose.x, pose.y, pose.yaw) == pytest.approx((0.25, 0.5, 0.25))
    assert poses.at(10.1) == Pose2D(1.0, 2.0, 1.0)


def test_the_yaw_is_interpolated_the_short_way_across_pi():
    poses = history((0.0, 0.0, 0.0, math.pi - 0.1), (0.1, 0.0, 0.0, -math.pi + 0.1))
    assert abs(poses.at(0.05).yaw) == pytest.approx(math.pi)
    assert poses.at(0.025).yaw == pytest.approx(math.pi - 0.05)


def test_a_stamp_after_the_newest_pose_has_no_pose_yet_and_is_ahead():
    poses = history((1.0, 0.0, 0.0, 0.0), (1.02, 0.1, 0.0, 0.0))
    assert poses.at(1.03) is None and poses.ahead(1.03)
    assert not poses.ahead(1.02) and not poses.ahead(0.5)
    assert PoseHistory(5.0).ahead(0.0)  # no odometry yet: wait for it


def test_no_pose_before_the_history_or_across_a_gap_in_odometry():
    poses = history((1.0, 0.0, 0.0, 0.0), (1.5, 1.0, 0.0, 0.0))  # 0.5 s without odometry
    assert poses.at(0.99) is None
    assert poses.at(1.25) is None  # where the robot was in between is not known
    assert poses.at(1.0) == Pose2D(0.0, 0.0, 0.0)


def test_odometry_out_of_order_is_kept_in_stamp_order_and_old_poses_are_forgotten():
    poses = history((1.0, 0.0, 0.0, 0.0), (1.2, 2.0, 0.0, 0.0), (1.1, 1.0, 0.0, 0.0), span=0.5)
    assert poses.at(1.15).x == pytest.approx(1.5)
    poses.add(1.65, Pose2D(3.0, 0.0, 0.0))
    assert poses.at(1.1) is None and poses.at(1.2) == Pose2D(2.0, 0.0, 0.0)
    assert poses.newest == 1.65
