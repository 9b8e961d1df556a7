"""Obstacle cells on real scenes against the per-cell reference built from their raw points.

The scenes are real stereo data (PCL's table + mug cloud; the Middlebury 2014 Motorcycle pair,
matched with OpenCV's SGBM and from its ground-truth disparity); `ccpp-perception-scenes` prints
the same table for docs/benchmark.md.
"""

import pytest

from ccpp_perception.tools.real_scenes import evaluate, load_scenes, VARIANTS


@pytest.fixture(scope='module')
def rows():
    scenes = load_scenes()
    assert len(scenes) == 3, 'a real scene is missing (../shared/data or test/data/real_scenes)'
    return evaluate(scenes, reference_points=5, variants=VARIANTS)


def test_every_real_scene_keeps_its_obstacles_within_one_cell_with_few_false_cells(rows):
    for row in rows:
        if row['variant'] == 'defaults':
            assert row['ground'] == 'ransac', row['scene']
            assert row['recall'] >= 0.95, row
            assert row['false_share'] <= 0.01, row


def test_the_pcl_outlier_rule_alone_frees_real_cells_of_the_stereo_motorcycle(rows):
    # The thin structure the issue saw go: spokes, the stand, the exhaust's edge.
    by = {(row['scene'], row['variant']): row for row in rows}
    sgbm = 'motorcycle (Middlebury, SGBM)'
    assert by[(sgbm, 'PCL outlier rule, no point minimum')]['missed_cells'] > 0
    assert by[(sgbm, 'defaults')]['missed_cells'] == 0
