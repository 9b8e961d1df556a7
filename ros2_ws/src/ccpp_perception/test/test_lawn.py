"""Lawn or not lawn, from colour: on real photographs, on real clouds, and on a built cloud."""

from pathlib import Path

import numpy as np
import pytest

from ccpp_perception.cloud_fields import pack_bgr, unpack_bgr
from ccpp_perception.lawn import classify_lawn, LAWN, lawn_pixels, LawnConfig, NOT_LAWN, UNSEEN
from ccpp_perception.pipeline import CameraMount, ObstacleGridPipeline, PipelineConfig
from ccpp_perception.tools.real_scenes import load_scenes

DATA = Path(__file__).parent / 'data' / 'real_scenes'

# Hand-drawn regions (rows, cols in pixels) of real photographs: ground with and without grass.
GRASS = {'a lawn before a building': ('building.jpg', (555, 600, 0, 740)),
         'a football pitch': ('messi5.jpg', (265, 335, 0, 210))}
NO_GRASS = {'cobbles': ('leuvenA.jpg', (430, 563, 0, 540)),
            'paving before the building': ('building.jpg', (533, 545, 470, 860)),
            'a concrete floor': ('motorcycle_left.png', (450, 500, 0, 110)),
            'a grey-green table top': ('stuff.jpg', (400, 480, 0, 640))}


def lawn_blocks(name: str, region, block: int = 10) -> np.ndarray:
    """Return, for each block x block pixels of a region, whether most of it is lawn."""
    import cv2
    r0, r1, c0, c1 = region
    pixels = lawn_pixels(cv2.imread(str(DATA / name))[r0:r1, c0:c1], LawnConfig())
    h, w = (pixels.shape[0] // block) * block, (pixels.shape[1] // block) * block
    share = pixels[:h, :w].reshape(h // block, block, w // block, block).mean(axis=(1, 3))
    return share >= 0.5


@pytest.mark.parametrize('what', sorted(GRASS))
def test_grass_in_real_photographs_is_lawn(what):
    assert lawn_blocks(*GRASS[what]).mean() == 1.0


@pytest.mark.parametrize('what', sorted(NO_GRASS))
def test_ground_without_grass_in_real_photographs_is_not_lawn(what):
    assert lawn_blocks(*NO_GRASS[what]).mean() <= 0.01


def test_packed_rgb_reads_as_the_zed_packs_it():
    bgr = np.array([[[10, 200, 30]]], dtype=np.uint8)  # blue 10, green 200, red 30
    assert unpack_bgr(pack_bgr(bgr)).tolist() == bgr.tolist()


def test_a_cloud_half_lawn_half_paving_gives_a_lawn_grid_with_the_border_between():
    mount = CameraMount(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)
    pipeline = ObstacleGridPipeline(PipelineConfig(mount=mount))
    xs, ys = np.meshgrid(np.arange(1.0, 3.0, 0.01), np.arange(-1.0, 1.0, 0.01))
    points = np.stack([xs, ys, np.full(xs.shape, -0.5)], axis=-1).astype(np.float32)
    # A hedge 20 cm high at x 2.5-2.6, as green as the lawn: an obstacle, never lawn ground.
    hedge = (xs >= 2.5) & (xs < 2.6)
    points[hedge, 2] = 0.2 - 0.5
    grass, paving = np.array([40, 160, 60], np.uint8), np.array([120, 125, 130], np.uint8)
    bgr = np.where((xs < 2.0)[..., None] | hedge[..., None], grass, paving).astype(np.uint8)
    result = classify_lawn(points, pack_bgr(bgr), np.array([0.0, 0.0, 1.0, 0.0]), pipeline,
                           LawnConfig(lawn_samples=10000))
    cell = lambda x, y: (int((y + 4.0) / 0.1), int((x + 4.0) / 0.1))  # noqa: E731
    assert result.grid[cell(1.55, 0.05)] == LAWN
    assert result.grid[cell(2.25, 0.05)] == NOT_LAWN
    assert result.grid[cell(2.55, 0.05)] == UNSEEN  # the hedge: no ground seen in that cell
    assert result.grid[cell(-1.0, 0.0)] == UNSEEN
    assert result.lawn_points[:, 0].max() < 2.0
    assert result.other_ground_points[:, 0].min() >= 2.0
    assert len(result.obstacle_points) and np.all(np.abs(result.obstacle_points[:, 0] - 2.55)
                                                  < 0.06)


def test_real_stereo_scenes_without_grass_have_no_lawn_cells():
    from dataclasses import replace
    from ccpp_perception.tools.real_scenes import level_mount
    for scene in load_scenes():
        config = PipelineConfig(**scene.scale)
        config = replace(config, mount=level_mount(scene.cloud, config.max_range))
        pipeline = ObstacleGridPipeline(config)
        points = np.ascontiguousarray(scene.cloud)
        plane = pipeline.process(points[..., :3]).ground_plane
        grid = classify_lawn(points[..., :3], points[..., 3], plane, pipeline, LawnConfig()).grid
        assert (grid == NOT_LAWN).sum() > 20, scene.name
        assert (grid == LAWN).sum() == 0, scene.name
