"""Each pipeline stage on small hand-built clouds, in base_link terms (camera at the origin)."""

import numpy as np

from ccpp_perception.pipeline import (CameraMount, GROUND, OBSTACLE, ObstacleGridPipeline,
                                      PipelineConfig, UNSEEN)


def level_camera(**settings) -> PipelineConfig:
    """Return settings for a camera 0.5 m above the ground, level, at the base_link origin."""
    return PipelineConfig(mount=CameraMount(0.0, 0.0, 0.5, 0.0, 0.0, 0.0), **settings)


def ground_patch(x0=1.0, x1=3.0, y0=-1.0, y1=1.0, step=0.02, height=0.0, camera_z=0.5):
    """Return camera-frame points of a flat patch at `height` in base_link."""
    xs, ys = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    return np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, height - camera_z)], axis=1)


def box_points(x0, x1, y0, y1, top, step=0.02, camera_z=0.5):
    """Return camera-frame points on the faces of a box standing on the ground."""
    faces = []
    for x in (x0, x1):
        ys, zs = np.meshgrid(np.arange(y0, y1, step), np.arange(0.0, top, step))
        faces.append(np.stack([np.full(ys.size, x), ys.ravel(), zs.ravel()], axis=1))
    for y in (y0, y1):
        xs, zs = np.meshgrid(np.arange(x0, x1, step), np.arange(0.0, top, step))
        faces.append(np.stack([xs.ravel(), np.full(xs.size, y), zs.ravel()], axis=1))
    points = np.concatenate(faces)
    points[:, 2] -= camera_z
    return points


def cell(config, x, y):
    return (int((y + config.grid_size / 2) / config.grid_resolution),
            int((x + config.grid_size / 2) / config.grid_resolution))


def test_flat_ground_becomes_free_cells_and_nothing_else():
    config = level_camera()
    result = ObstacleGridPipeline(config).process(ground_patch())
    assert result.ground_source == 'ransac'
    assert (result.grid == OBSTACLE).sum() == 0
    assert result.grid[cell(config, 2.0, 0.0)] == GROUND
    assert result.grid[cell(config, -2.0, 0.0)] == UNSEEN


def test_a_box_on_the_ground_is_an_obstacle_where_it_stands():
    config = level_camera()
    cloud = np.concatenate([ground_patch(), box_points(2.0, 2.3, 0.4, 0.7, 0.4)])
    grid = ObstacleGridPipeline(config).process(cloud).grid
    rows, cols = np.nonzero(grid == OBSTACLE)
    xs = cols * config.grid_resolution - config.grid_size / 2
    ys = rows * config.grid_resolution - config.grid_size / 2
    assert len(rows) > 0
    # Cell corners: the box spans x 2.0-2.3 and y 0.4-0.7, one cell of slack each way.
    assert xs.min() >= 1.9 - 1e-9 and xs.max() <= 2.3 + 1e-9
    assert ys.min() >= 0.3 - 1e-9 and ys.max() <= 0.7 + 1e-9


def test_sparse_outliers_in_the_air_create_no_obstacle():
    config = level_camera()
    rng = np.random.default_rng(3)
    outliers = np.column_stack([rng.uniform(1, 3, 40), rng.uniform(-1, 1, 40),
                                rng.uniform(0.15, 0.5, 40) - 0.5])
    result = ObstacleGridPipeline(config).process(np.concatenate([ground_patch(), outliers]))
    assert (result.grid == OBSTACLE).sum() == 0


def test_points_above_the_robot_height_do_not_block():
    config = level_camera(obstacle_max_height=0.6)
    branch = ground_patch(2.0, 2.4, -0.2, 0.2, height=0.9)
    grid = ObstacleGridPipeline(config).process(np.concatenate([ground_patch(), branch])).grid
    assert (grid == OBSTACLE).sum() == 0


def test_tilted_ground_within_the_limit_is_found_by_ransac():
    config = level_camera()
    patch = ground_patch()
    patch[:, 2] += 0.1 * (patch[:, 0] - 2.0)  # a 5.7 degree slope
    result = ObstacleGridPipeline(config).process(patch)
    assert result.ground_source == 'ransac'
    assert np.degrees(np.arccos(result.ground_plane[2])) > 4.0
    assert (result.grid == OBSTACLE).sum() == 0


def test_too_little_ground_falls_back_to_the_mounting_plane():
    config = level_camera()
    wall = box_points(2.0, 2.02, -1.0, 1.0, 0.5)
    result = ObstacleGridPipeline(config).process(wall)
    assert result.ground_source == 'mounting'
    np.testing.assert_allclose(result.ground_plane, [0, 0, 1, 0])
    assert (result.grid == OBSTACLE).sum() > 0


def test_range_limits_and_invalid_points_are_dropped():
    config = level_camera(max_range=2.0)
    cloud = np.concatenate([ground_patch(1.0, 3.0), np.full((10, 3), np.nan)])
    grid = ObstacleGridPipeline(config).process(cloud).grid
    assert grid[cell(config, 1.5, 0.0)] == GROUND
    assert grid[cell(config, 2.8, 0.0)] == UNSEEN


def test_camera_mounting_pitch_is_applied():
    # A camera pitched down by 0.5 rad sees the ground ahead of it.
    mount = CameraMount(0.0, 0.0, 0.5, 0.0, 0.5, 0.0)
    config = PipelineConfig(mount=mount)
    base = ground_patch(camera_z=0.0)
    camera = (base - mount.translation()) @ mount.rotation()  # base_link -> camera frame
    grid = ObstacleGridPipeline(config).process(camera).grid
    assert grid[cell(config, 2.0, 0.0)] == GROUND
    assert (grid == OBSTACLE).sum() == 0
