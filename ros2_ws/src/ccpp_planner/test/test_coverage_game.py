"""The coverage game follows the thesis rules: sensing window, bumps, budget, reachability."""

import numpy as np
import pytest

from ccpp_planner.game.coverage_game import CoverageGames, reachable_cells, RewardConfig
from ccpp_planner.game.grid import DOWN, FREE, LEFT, OBSTACLE, RIGHT, UNKNOWN, UP, VISITED


def single_game(obstacles, start, budget=50, radius=2):
    obstacles = np.array(obstacles, dtype=bool)
    game = CoverageGames(1, *obstacles.shape, radius=radius)
    game.reset_game(0, obstacles, start, budget)
    return game


def test_robot_sees_exactly_the_square_window_around_it():
    game = single_game(np.zeros((10, 10)), (5, 5), radius=2)
    known = game.known[0]
    seen = known != UNKNOWN
    assert seen[3:8, 3:8].all()
    assert seen.sum() == 25
    assert known[5, 5] == VISITED and known[3, 3] == FREE


def test_window_is_clipped_at_the_border_and_reveals_obstacles():
    obstacles = np.zeros((6, 6))
    obstacles[1, 1] = True
    obstacles[4, 4] = True
    game = single_game(obstacles, (0, 0), radius=2)
    known = game.known[0]
    assert (known != UNKNOWN).sum() == 9
    assert known[1, 1] == OBSTACLE
    assert known[4, 4] == UNKNOWN


def test_move_into_an_obstacle_is_a_bump_that_counts_as_a_move():
    game = single_game([[0, 1], [0, 0]], (0, 0))
    reward, done, new_cell, bumped = game.step(np.array([RIGHT]))
    assert tuple(game.robot[0]) == (0, 0)
    assert bumped[0] and not new_cell[0]
    assert game.moves[0] == 1 and game.bumps[0] == 1
    r = RewardConfig()
    assert reward[0] == pytest.approx(r.r_obstacle + r.r_movement)


def test_move_across_the_border_is_a_bump():
    game = single_game(np.zeros((3, 3)), (0, 0))
    game.step(np.array([UP]))
    game.step(np.array([LEFT]))
    assert tuple(game.robot[0]) == (0, 0)
    assert game.bumps[0] == 2 and game.moves[0] == 2


def test_new_cell_is_rewarded_and_a_revisit_is_counted():
    game = single_game(np.zeros((3, 3)), (0, 0))
    reward, _, new_cell, _ = game.step(np.array([DOWN]))
    r = RewardConfig()
    assert new_cell[0] and reward[0] == pytest.approx(r.r_coverage + r.r_movement)
    game.step(np.array([UP]))
    assert game.revisits[0] == 1 and game.covered[0] == 2


def test_episode_ends_when_the_budget_is_spent_with_the_end_penalty():
    game = single_game(np.zeros((5, 5)), (0, 0), budget=2)
    game.step(np.array([RIGHT]))
    reward, done, _, _ = game.step(np.array([RIGHT]))
    r = RewardConfig()
    assert done[0] and game.budget_left[0] == 0
    assert reward[0] == pytest.approx(r.r_coverage + r.r_movement + r.r_end)
    # A finished game does not move any more.
    game.step(np.array([DOWN]))
    assert tuple(game.robot[0]) == (0, 2) and game.moves[0] == 2


def test_episode_ends_when_every_reachable_cell_is_visited():
    # The right column is cut off by the wall: only the two left cells are reachable.
    game = single_game([[0, 1, 0], [0, 1, 0]], (0, 0), budget=100)
    assert game.reachable[0] == 2
    _, done, _, _ = game.step(np.array([DOWN]))
    assert done[0] and game.coverage()[0] == 1.0


def test_reachable_cells_are_the_free_cells_4_connected_to_the_start():
    obstacles = np.array([[0, 1, 0],
                          [1, 0, 0],
                          [0, 0, 0]], dtype=bool)
    assert reachable_cells(obstacles, (0, 0)).sum() == 1
    assert reachable_cells(obstacles, (2, 2)).sum() == 6
    with pytest.raises(ValueError, match='inside an obstacle'):
        reachable_cells(obstacles, (0, 1))


def test_a_game_started_from_a_known_map_plays_on_as_the_original():
    rng = np.random.default_rng(3)
    obstacles = np.zeros((8, 8), dtype=bool)
    obstacles[2:4, 3:6] = True
    original = single_game(obstacles, (0, 0), budget=60)
    for action in (RIGHT, RIGHT, DOWN, DOWN, LEFT):
        original.step(np.array([action]))
    copy = CoverageGames(1, 8, 8, radius=2)
    robot = tuple(original.robot[0])
    copy.reset_game(0, obstacles, robot, int(original.budget_left[0]), original.known[0])
    assert copy.covered[0] == original.covered[0] == 6  # the start and five new cells
    np.testing.assert_array_equal(copy.known[0], original.known[0])
    for action in rng.integers(0, 4, size=30):
        a, b = original.step(np.array([action])), copy.step(np.array([action]))
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    wrong = original.known[0].copy()
    wrong[2, 3] = FREE  # a sensed obstacle that the map does not have
    with pytest.raises(ValueError, match='disagrees'):
        copy.reset_game(0, obstacles, robot, 10, wrong)


def test_batched_games_step_independently():
    games = CoverageGames(2, 4, 4)
    games.reset_game(0, np.zeros((4, 4), dtype=bool), (0, 0), 10)
    games.reset_game(1, np.zeros((4, 4), dtype=bool), (3, 3), 10)
    games.step(np.array([DOWN, UP]))
    assert tuple(games.robot[0]) == (1, 0) and tuple(games.robot[1]) == (2, 3)
    assert list(games.covered) == [2, 2]


def test_reward_values_come_from_the_yaml_config(tmp_path):
    config = tmp_path / 'game.yaml'
    config.write_text('rewards:\n  r_coverage: 2.0\n  r_end: -10\n')
    rewards = RewardConfig.from_yaml(config)
    assert rewards.r_coverage == 2.0 and rewards.r_end == -10.0
    assert rewards.r_movement == RewardConfig().r_movement
    config.write_text('rewards:\n  r_cover: 2.0\n')
    with pytest.raises(ValueError, match='unknown reward terms'):
        RewardConfig.from_yaml(config)
