"""Fusing perception grids into the coverage map: pose transform, evidence, clearing."""

import math

import numpy as np

from ccpp_planner.game.grid import (ACTION_DIRECTIONS, ACTIONS, DOWN, FREE, LEFT, neighbour,
                                    OBSTACLE, RIGHT, to_occupancy_rows, UNKNOWN, UP, VISITED)
from ccpp_planner.runtime.coverage_map import CoverageMap, Pose2D


def robot_grid(value_ahead, ahead=(0.3, 0.7), size=30, resolution=0.1):
    """Return a base_link grid (3 m, 0.1 m cells), free, with `value_ahead` at x in `ahead`."""
    grid = np.zeros((size, size), dtype=np.int8)
    x = (np.arange(size) + 0.5) * resolution - size * resolution / 2
    cols = (x >= ahead[0]) & (x < ahead[1])
    rows = np.abs(x) < 0.2
    grid[np.ix_(rows, cols)] = value_ahead
    return grid, resolution, (-size * resolution / 2, -size * resolution / 2)


def test_an_obstacle_ahead_lands_in_the_cell_of_the_move_towards_that_heading():
    # Facing +x the cell ahead is `right` of the robot's cell, facing +y it is `up`, facing -x
    # `left`: the game's moves mean the same directions on the robot (ccpp_planner.game.grid).
    robot = (2, 2)
    for yaw, move in ((0.0, RIGHT), (math.pi / 2, UP), (math.pi, LEFT), (-math.pi / 2, DOWN)):
        cell = neighbour(robot, move)
        cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0)
        grid, resolution, origin = robot_grid(100)
        for _ in range(2):  # mark_after: two views in a row
            cmap.fuse_grid(grid, resolution, origin, Pose2D(1.25, 1.25, yaw))
        assert cmap.states[cell] == OBSTACLE, (yaw, cmap.states)
        assert cmap.states[2, 2] == FREE


def test_repeated_free_observations_clear_a_moved_obstacle():
    cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0, clear_after=3)
    pose = Pose2D(1.25, 1.25, 0.0)
    for _ in range(2):
        cmap.fuse_grid(*robot_grid(100), pose)
    for seen in range(3):
        assert cmap.states[2, 3] == OBSTACLE
        cmap.fuse_grid(*robot_grid(0), pose)
    assert cmap.states[2, 3] == FREE


def test_a_thin_strip_seen_free_never_clears_an_obstacle():
    cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0, clear_after=3)
    pose = Pose2D(1.25, 1.25, 0.0)
    for _ in range(2):
        cmap.fuse_grid(*robot_grid(100), pose)
    grid, resolution, origin = robot_grid(0)
    grid[:] = -1
    grid[13:17, 18] = 0  # one 0.1 m column (x 0.3-0.4 m) at the near edge of the cell ahead
    for _ in range(5):
        cmap.fuse_grid(grid, resolution, origin, pose)
    assert cmap.states[2, 3] == OBSTACLE
    fresh = CoverageMap(5, 5, 0.5, 0.0, 0.0)
    fresh.fuse_grid(grid, resolution, origin, pose)
    assert fresh.states[2, 3] == FREE and fresh.states[2, 4] == UNKNOWN


def test_visited_cells_stay_visited_and_the_area_bound_is_kept():
    cmap = CoverageMap(4, 4, 0.5, 0.0, 0.0)
    assert cmap.mark_visited((1, 1)) and not cmap.mark_visited((1, 1))
    allowed = np.ones((4, 4), dtype=bool)
    allowed[:, 3] = False
    cmap.bound_by(allowed)
    cmap.fuse_grid(*robot_grid(0), Pose2D(0.75, 0.75, 0.0))
    assert cmap.states[1, 1] == VISITED
    assert (cmap.states[:, 3] == OBSTACLE).all()
    assert cmap.counts((1, 1))['covered_cells'] == 1


def test_one_stray_obstacle_point_in_a_sliver_seen_at_the_edge_does_not_block_a_cell():
    # Only the nearest 0.1 m strip of the cell ahead, (2, 3), is in view; depth noise put one
    # obstacle grid cell into it. Two such grid cells do block it.
    for stray, blocked in ((1, False), (2, True)):
        cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0)
        grid = np.full((30, 30), -1, dtype=np.int8)
        # Seen: y within 0.2 m of the robot, x from 0.0 to 0.35 m ahead; the cell ahead starts at
        # x = 0.25 m, so only its first 0.1 m column of grid cells (4 of its 25) is in view.
        grid[13:17, 15:18] = 0
        grid[13:13 + stray, 17] = 100
        for _ in range(2):
            cmap.fuse_grid(grid, 0.1, (-1.5, -1.5), Pose2D(1.25, 1.25, 0.0))
        assert (cmap.states[2, 3] == OBSTACLE) == blocked, (stray, cmap.states)


def test_each_move_of_the_game_goes_the_same_way_in_odom():
    cmap = CoverageMap(6, 8, 0.5, -1.0, 2.0)
    robot = (3, 4)
    x, y = cmap.centre_of(robot)
    assert cmap.cell_of(x, y) == robot
    for action, name in enumerate(ACTIONS):
        nx, ny = cmap.centre_of(neighbour(robot, action))
        direction = np.array([nx - x, ny - y]) / cmap.cell_size
        assert direction.tolist() == ACTION_DIRECTIONS[action].tolist(), name
    # Row 0 is the +y edge; the lower-left corner is the origin, as in an OccupancyGrid.
    assert cmap.cell_of(-1.0 + 0.01, 2.0 + 0.01) == (5, 0)
    assert cmap.cell_of(-1.0 + 0.01, 2.0 + 6 * 0.5 - 0.01) == (0, 0)
    marked = np.zeros((6, 8), dtype=bool)
    marked[5, 0] = True
    assert to_occupancy_rows(marked)[0, 0]  # OccupancyGrid row 0 is the lowest y


def test_a_prior_map_bounds_the_area_to_its_free_cells():
    cmap = CoverageMap(4, 4, 0.5, 0.0, 0.0)
    prior = np.full((20, 20), 100, dtype=np.int8)  # 0.1 m cells, OccupancyGrid row order
    prior[:10, :10] = 0  # free: x and y in [0, 1) m, the lower-left 2 x 2 cells
    cmap.states[:] = FREE
    cmap.bound_by(cmap.allowed_by_prior(prior, 0.1, (0.0, 0.0)))
    expected = np.full((4, 4), OBSTACLE)
    expected[2:, :2] = FREE
    assert (cmap.states == expected).all()
    assert cmap.outside.sum() == 12


def test_obstacle_evidence_in_one_view_only_marks_nothing():
    # A flying pixel or a slightly tilted ground fit puts points in one view; a real obstacle is
    # in the next view too.
    cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0)
    pose = Pose2D(1.25, 1.25, 0.0)
    cmap.fuse_grid(*robot_grid(100), pose)
    cmap.fuse_grid(*robot_grid(0), pose)
    cmap.fuse_grid(*robot_grid(100), pose)
    assert cmap.states[2, 3] == FREE
    cmap.fuse_grid(*robot_grid(100), pose)
    assert cmap.states[2, 3] == OBSTACLE


def test_obstacle_evidence_beyond_the_obstacle_range_neither_marks_nor_frees_a_cell():
    # 2.3-2.7 m ahead: stereo noise smears faces into the next cell at that range, view after
    # view. The cell keeps its state; nearer, the same evidence marks it.
    cmap = CoverageMap(5, 10, 0.5, 0.0, 0.0, obstacle_range=2.0)
    grid, resolution, origin = robot_grid(100, ahead=(2.3, 2.7), size=60)
    for _ in range(5):
        cmap.fuse_grid(grid, resolution, origin, Pose2D(0.25, 1.25, 0.0))
    assert cmap.states[2, 5] == UNKNOWN and cmap.states[2, 1] == FREE
    nearer, resolution, origin = robot_grid(100, ahead=(1.8, 2.2), size=60)
    for _ in range(2):  # the same place, 0.5 m nearer
        cmap.fuse_grid(nearer, resolution, origin, Pose2D(0.75, 1.25, 0.0))
    assert cmap.states[2, 5] == OBSTACLE


def test_ground_seen_not_lawn_twice_in_a_row_is_outside_the_area_until_seen_lawn_again():
    cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0, clear_after=3)
    pose = Pose2D(1.25, 1.25, 0.0)
    paving = robot_grid(100)  # 100: not lawn, in the cell ahead; 0 (lawn) everywhere else
    cmap.fuse_lawn(*paving, pose)
    assert not cmap.not_lawn.any() and cmap.states[2, 3] == UNKNOWN  # one view marks nothing
    cmap.fuse_lawn(*paving, pose)
    assert cmap.not_lawn[2, 3] and cmap.not_lawn.sum() == 1
    assert cmap.states[2, 3] == OBSTACLE and cmap.outside[2, 3]
    for _ in range(2):
        cmap.fuse_lawn(*robot_grid(0), pose)
        assert cmap.not_lawn[2, 3]
    cmap.fuse_lawn(*robot_grid(0), pose)
    assert not cmap.not_lawn.any() and cmap.states[2, 3] == UNKNOWN


def test_a_cell_seen_not_lawn_is_never_owed_and_a_visited_one_stays_visited():
    cmap = CoverageMap(5, 5, 0.5, 0.0, 0.0)
    cmap.fuse_grid(*robot_grid(0, ahead=(-1.5, 1.5)), Pose2D(1.25, 1.25, 0.0))
    cmap.mark_visited((2, 2))
    paving = robot_grid(100, ahead=(-0.25, 0.75))  # the robot's own cell and the one ahead
    for _ in range(2):
        cmap.fuse_lawn(*paving, Pose2D(1.25, 1.25, 0.0))
    assert cmap.states[2, 2] == VISITED and not cmap.not_lawn[2, 2]
    assert cmap.not_lawn[2, 3]
    # It was seen free before: now outside, so no longer reachable nor owed.
    assert cmap.states[2, 3] == OBSTACLE and not cmap.reachable((2, 2))[2, 3]
