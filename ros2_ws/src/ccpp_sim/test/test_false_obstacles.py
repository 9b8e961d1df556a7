"""No free cell of the garden becomes an obstacle: the scene where the closed loop lost cells.

The bundled garden, the simulated ZED (depth noise, flying pixels), the perception pipeline and
the planner's coverage map, without ROS: the robot stands where, driving the demo's path, the
map used to take a free cell next to a tree or the lawn's edge for an obstacle (seen from about
2.5 m, where depth noise smears a tree's face into the next cell in view after view, and from
under 1 m, where a stray point or a slightly tilted ground fit marks a cell in one view).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from ccpp_perception.pipeline import CameraMount, ObstacleGridPipeline, PipelineConfig
from ccpp_perception.tools.synthetic import render_cloud, ZedCamera
from ccpp_planner.game.grid import OBSTACLE
from ccpp_planner.runtime.coverage_map import CoverageMap, Pose2D
from ccpp_sim.world import SimWorld

WORLD = Path(__file__).resolve().parents[1] / 'worlds' / 'small_garden.txt'
# (x, y, yaw) in odom where the demo's path first marked a false obstacle with the old fusion.
POSES = [(3.75, 3.45, -1.57), (1.25, 0.25, 1.64), (2.75, 0.85, 1.57), (2.75, 1.25, 2.77),
         (0.85, 2.75, 0.0), (0.75, 0.25, 0.9), (3.75, 1.05, -1.57), (2.75, 0.75, 0.3),
         (0.25, 3.05, 1.57)]


def fuse_views(seed: int, frames: int = 5, **fusion) -> CoverageMap:
    """Fuse `frames` clouds from each pose (sim_node's camera and noise) into a coverage map."""
    world = SimWorld.from_file(WORLD, 0.5)
    fx = 160 / math.tan(0.75)  # sim_node: 320 x 180, 1.5 rad horizontal field of view
    camera = ZedCamera(320, 180, fx, fx, 10.0, CameraMount(0.25, 0.0, 0.45, 0.0, 0.35))
    pipeline = ObstacleGridPipeline(PipelineConfig())
    coverage = CoverageMap(8, 8, 0.5, 0.0, 0.0, **fusion)
    rng = np.random.default_rng(seed)
    boxes = world.boxes()
    for x, y, yaw in POSES:
        for _ in range(frames):
            cloud = render_cloud(camera, boxes, rng, 0.05, 0.001, 0.005, (x, y, yaw))
            grid = pipeline.process(cloud).grid
            coverage.fuse_grid(grid, 0.1, (-4.0, -4.0), Pose2D(x, y, yaw))
    return coverage


@pytest.mark.slow
def test_the_scene_reproduces_false_obstacles_with_one_view_and_no_range_limit():
    world = SimWorld.from_file(WORLD, 0.5)
    false = [int(((fuse_views(seed, mark_after=1, obstacle_range=math.inf).states == OBSTACLE)
                  & ~world.obstacles).sum()) for seed in (0, 1)]
    assert sum(false) > 0, 'the scene no longer shows the old failure: the test proves nothing'


@pytest.mark.slow
@pytest.mark.parametrize('seed', [0, 1])
def test_no_free_cell_becomes_an_obstacle_and_the_trees_nearby_are_found(seed):
    world = SimWorld.from_file(WORLD, 0.5)
    coverage = fuse_views(seed)
    false = np.argwhere((coverage.states == OBSTACLE) & ~world.obstacles)
    assert len(false) == 0, f'free cells taken as obstacles: {false.tolist()}'
    # Every real obstacle that one view marked from within 2 m is found by the new rule too.
    single_view = fuse_views(seed, mark_after=1, obstacle_range=2.0)
    seen = (single_view.states == OBSTACLE) & world.obstacles
    assert seen.sum() >= 4, 'the poses see the trees and the bed'
    missed = np.argwhere(seen & (coverage.states != OBSTACLE))
    assert len(missed) == 0, f'real obstacles not found: {missed.tolist()}'
