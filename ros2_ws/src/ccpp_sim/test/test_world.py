"""The simulated world: text worlds, obstacle boxes, dropping obstacles, the differential drive."""

import math

import numpy as np

from ccpp_sim.world import RobotState, SimWorld, step_diff_drive


def write_world(tmp_path, text):
    path = tmp_path / 'world.txt'
    path.write_text(text)
    return SimWorld.from_file(path, 0.5)


def test_a_text_world_is_drawn_as_seen_from_above_its_top_line_at_the_largest_y(tmp_path):
    world = write_world(tmp_path, '; a comment\nT..\n...\n..#\n')
    assert world.obstacles.shape == (3, 3)
    assert world.obstacles[2, 2] and world.heights[2, 2] == 1.0  # '#' on the bottom line
    assert world.obstacles[0, 0] and world.heights[0, 0] == 1.5  # 'T' on the top line
    assert world.cell_of(1.2, 0.2) == (2, 2) and world.centre_of((0, 0)) == (0.25, 1.25)
    assert world.is_blocked(1.2, 0.2) and not world.is_blocked(0.2, 0.2)
    assert world.is_blocked(-0.1, 0.2)  # outside the world


def test_boxes_merge_row_runs_sit_inside_their_cells_and_wall_the_border(tmp_path):
    world = write_world(tmp_path, '....\n.##.\n')
    boxes = world.boxes(inset=0.08)
    x0, x1, y0, y1, height = boxes[0]
    assert np.allclose((x0, x1, y0, y1, height), (0.58, 1.42, 0.08, 0.42, 1.0))
    assert len(boxes) == 1 + 4
    assert all(b[1] < 0 or b[0] > 2.0 or b[2] < 0 or b[3] > 1.0 for b in boxes[1:])


def test_a_dropped_obstacle_blocks_the_cells_it_covers(tmp_path):
    world = write_world(tmp_path, '....\n....\n')
    assert world.drop_obstacle(1.25, 0.75, 0.3, 0.8) == [(0, 2)]
    assert world.is_blocked(1.25, 0.75)
    assert world.heights[0, 2] == 0.8


def test_the_drive_integrates_commands_and_stops_at_obstacles(tmp_path):
    world = write_world(tmp_path, '....\n..#.\n')
    rng = np.random.default_rng(0)
    state = RobotState(0.25, 0.25, 0.0)
    for _ in range(50):
        assert step_diff_drive(state, 0.5, 0.0, 0.02, world, rng)
    assert math.isclose(state.x, 0.75, abs_tol=1e-9) and state.y == 0.25
    state = RobotState(1.25, 0.75, -math.pi / 2)  # heading down into the '#' cell
    moved = [step_diff_drive(state, 0.5, 0.0, 0.02, world, rng) for _ in range(50)]
    assert not all(moved) and state.y >= 0.5 and state.linear == 0.0
