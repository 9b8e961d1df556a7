"""Each pipeline stage on small hand-built clouds, in base_link terms (camera at the origin)."""

import numpy as np
import pytest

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


def test_voxel_centroids_are_those_of_open3d_voxel_down_sample():
    import open3d as o3d
    config = level_camera()
    pipeline = ObstacleGridPipeline(config)
    rng = np.random.default_rng(3)
    camera = rng.uniform([0.5, -2.0, -0.6], [3.5, 2.0, 0.3], size=(20000, 3))
    cropped, bound = pipeline.crop(camera)
    centroids = pipeline.voxelize(cropped, bound)
    pipeline.remove_outliers(centroids)  # releases the lattice
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(camera + [0.0, 0.0, 0.5]))
    cloud = cloud.crop(o3d.geometry.AxisAlignedBoundingBox(pipeline.low, pipeline.high))
    expected = np.asarray(cloud.voxel_down_sample(config.voxel_size).points)
    assert len(centroids) == len(expected)
    order = np.lexsort(centroids.T)
    np.testing.assert_allclose(centroids[order], expected[np.lexsort(expected.T)], atol=1e-6)


@pytest.mark.parametrize('scene', ['surface', 'volume'])
def test_outlier_statistic_uses_the_exact_k_nearest_neighbours(scene):
    from scipy.spatial import cKDTree
    config = level_camera()
    pipeline = ObstacleGridPipeline(config)
    rng = np.random.default_rng(5)
    if scene == 'surface':
        points = ground_patch(step=0.03) + rng.normal(0.0, 0.01, size=(1, 3))
    else:  # sparse: the nearest neighbours lie one to three voxels away, in any direction
        points = rng.uniform([1.0, -0.3, -0.4], [1.4, 0.3, -0.1], size=(1500, 3))
    outliers = rng.uniform([0.5, -3.0, -0.4], [3.9, 3.0, 0.5], size=(60, 3))
    cropped, bound = pipeline.crop(np.concatenate([points, outliers]))
    centroids = pipeline.voxelize(cropped, bound)
    mean = pipeline.mean_neighbour_distances(centroids)
    distances, _ = cKDTree(centroids).query(centroids, k=9)
    np.testing.assert_allclose(mean, distances[:, 1:].mean(axis=1), rtol=1e-9)
    assert (pipeline._slots == -1).all(), 'the voxel lattice scratch is left clean'


def test_grid_equals_the_open3d_reference_on_a_box_scene_with_outliers():
    from ccpp_perception.tools.reference import reference_grid
    config = level_camera()
    rng = np.random.default_rng(8)
    points = np.concatenate([ground_patch(step=0.02), box_points(2.0, 2.4, -0.3, 0.1, 0.4),
                             rng.uniform([0.5, -2.0, -0.4], [3.5, 2.0, 0.5], size=(80, 3))])
    points += rng.normal(0.0, 0.004, size=points.shape)
    ours = ObstacleGridPipeline(config).process(points).grid
    assert (ours == OBSTACLE).sum() > 0
    np.testing.assert_array_equal(ours == OBSTACLE, reference_grid(points, config) == OBSTACLE)


def test_neighbour_search_looks_past_a_nearer_ring_when_the_centroid_sits_at_a_voxel_face():
    from ccpp_perception.voxels import lattice_mean_neighbour_distance, mean_neighbour_distance
    # Unit voxels from the origin. p sits just inside the low x face of voxel (5, 5, 5); its
    # nearest neighbour q (1.2 away) lies two voxels down x, a farther one s (1.4) in the next
    # voxel up y. The first ring finds only s; the search must go on to find q.
    centroids = np.array([[5.001, 5.5, 5.5], [3.801, 5.5, 5.5], [5.001, 6.9, 5.5]])
    dims = np.array([10, 10, 10])
    voxels = np.floor(centroids).astype(np.int64)
    cells = (voxels[:, 2] * dims[1] + voxels[:, 1]) * dims[0] + voxels[:, 0]
    slots = np.full(1000, -1, dtype=np.int32)
    slots[cells] = np.arange(3)
    mean = lattice_mean_neighbour_distance(centroids, cells, slots, dims, np.zeros(3), 1.0, 1)
    np.testing.assert_allclose(mean, [1.2, 1.2, 1.4])
    # The same in buckets from the smallest corner: with two far points the cells are unit
    # cells from (0, 0, 0) again.
    points = np.concatenate([centroids, [[0.0, 0.0, 0.0], [9.9, 9.9, 9.9]]])
    mean = mean_neighbour_distance(points, np.arange(3), 1, 1.0, -1)
    np.testing.assert_allclose(mean, [1.2, 1.2, 1.4])


@pytest.mark.parametrize('max_ring', [2, 3, -1])
def test_bucket_neighbour_search_is_exact_or_gives_up_with_nan(max_ring):
    from scipy.spatial import cKDTree
    from ccpp_perception.voxels import mean_neighbour_distance
    rng = np.random.default_rng(11)
    points = np.concatenate([rng.uniform(0.0, 1.0, size=(400, 3)),
                             rng.uniform(-5.0, 5.0, size=(40, 3))])
    queries = np.arange(0, len(points), 3)
    mean = mean_neighbour_distance(points, queries, 8, 0.1, max_ring)
    distances, _ = cKDTree(points).query(points[queries], k=9)
    expected = distances[:, 1:].mean(axis=1)
    answered = ~np.isnan(mean)
    np.testing.assert_allclose(mean[answered], expected[answered], rtol=1e-12)
    if max_ring < 0:
        assert answered.all()
    else:
        assert answered.any() and not answered.all(), 'far outliers need more rings than allowed'
    assert np.isnan(mean_neighbour_distance(points[:8], np.arange(8), 8, 0.1, -1)).all()
    # Cells far too small for the cloud's extent: coarser buckets, the same distances.
    tiny = mean_neighbour_distance(points, queries, 8, 1e-6, -1)
    np.testing.assert_allclose(tiny, expected, rtol=1e-12)


def test_the_ground_under_a_wrong_mounting_gives_the_mounting_back():
    from ccpp_perception.pipeline import CameraMount, check_mount, ObstacleGridPipeline
    from ccpp_perception.tools.synthetic import render_cloud, ZedCamera
    true = CameraMount(0.25, 0.0, 0.62, 0.03, 0.48, 0.0)
    camera = ZedCamera(640, 360, 350.0, 350.0, 8.0, true)
    points = render_cloud(camera, (), np.random.default_rng(1), 0.1, 0.0, 0.005)[..., :3]
    result = ObstacleGridPipeline().process(points)  # the default mounting: z 0.45, pitch 0.35
    assert result.ground_source == 'ransac'
    check = check_mount(result.ground_plane, CameraMount())
    assert check.tilt > 0.1 and check.height < -0.15
    assert abs(check.estimate.z - true.z) < 0.02
    assert abs(check.estimate.pitch - true.pitch) < 0.01
    assert abs(check.estimate.roll - true.roll) < 0.01
    right = ObstacleGridPipeline().process(render_cloud(
        ZedCamera(640, 360, 350.0, 350.0, 8.0, CameraMount()), (), np.random.default_rng(1),
        0.1, 0.0, 0.005)[..., :3])
    agreed = check_mount(right.ground_plane, CameraMount())
    assert agreed.tilt < 0.01 and abs(agreed.height) < 0.01


@pytest.mark.parametrize('step, organized', [(12, True), (16, True), (20, True), (32, True),
                                             (12, False), (16, False), (20, False)])
def test_after_warm_up_no_cloud_layout_compiles_anything_on_its_first_frame(step, organized):
    from ccpp_perception import voxels
    from ccpp_perception.cloud_fields import xyz_view
    from sensor_msgs.msg import PointField
    pipeline = ObstacleGridPipeline()
    pipeline.warm_up()
    loops = [getattr(voxels, name) for name in dir(voxels)
             if hasattr(getattr(voxels, name), 'signatures')]
    compiled = {loop.__name__: len(loop.signatures) for loop in loops}
    width, height = (64, 36) if organized else (64 * 36, 1)
    data = np.zeros((64 * 36, step // 4), dtype=np.float32)
    data[:, 0] = np.linspace(0.5, 4.0, len(data))
    data[:, 2] = -0.45
    fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
              for i, n in enumerate('xyz')]
    points = xyz_view(fields, step, width, height, False, memoryview(data.tobytes()),
                      step * width)
    pipeline.process(points[0] if height == 1 else points)
    assert {loop.__name__: len(loop.signatures) for loop in loops} == compiled


def pole_points(x, y, top, radius=0.01, step=0.004, camera_z=0.5):
    """Return camera-frame points on a thin upright pole (a chair leg, a spoke), densely seen."""
    angles = np.linspace(0.0, np.pi, 6)  # the half the camera sees
    zs = np.arange(0.0, top, step)
    a, z = np.meshgrid(angles, zs)
    return np.stack([x - radius * np.sin(a.ravel()), y + radius * np.cos(a.ravel()),
                     z.ravel() - camera_z], axis=1)


def test_a_thin_pole_seen_densely_stays_an_obstacle_where_the_pcl_rule_deletes_it():
    # One voxel wide: its voxels have two neighbours each, the shape the statistical rule
    # calls outliers, yet every voxel holds dozens of points.
    cloud = np.concatenate([ground_patch(), pole_points(2.05, 0.35, 0.5)])
    config = level_camera()
    kept = ObstacleGridPipeline(config).process(cloud).grid
    assert kept[cell(config, 2.05, 0.35)] == OBSTACLE
    pcl = ObstacleGridPipeline(level_camera(outlier_keep_points=0)).process(cloud).grid
    assert pcl[cell(config, 2.05, 0.35)] != OBSTACLE


def test_a_cell_with_fewer_obstacle_points_than_the_minimum_stays_free():
    config = level_camera()
    # Two stray points 20 cm up over the ground, in the same cell, next to a real box.
    strays = np.array([[1.52, -0.52, 0.2 - 0.5], [1.56, -0.55, 0.22 - 0.5]])
    cloud = np.concatenate([ground_patch(), box_points(2.0, 2.3, 0.4, 0.7, 0.4), strays])
    grid = ObstacleGridPipeline(level_camera(outlier_keep_points=1)).process(cloud).grid
    assert grid[cell(config, 1.55, -0.55)] == GROUND
    assert grid[cell(config, 2.0, 0.5)] == OBSTACLE
    one = ObstacleGridPipeline(level_camera(outlier_keep_points=1, obstacle_min_points=1))
    assert one.process(cloud).grid[cell(config, 1.55, -0.55)] == OBSTACLE
