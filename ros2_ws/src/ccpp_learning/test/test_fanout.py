"""Fan-out over Ray gives the same games as the local process pool."""

import json

import pytest

from ccpp_learning.bench import main as bench_main

ray = pytest.importorskip('ray', reason='ray is in requirements.txt; run make setup')


@pytest.fixture(scope='module')
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def paths(folder):
    document = json.loads((folder / 'results.json').read_text())
    return {name: [e['path'] for e in episodes] for name, episodes in document['episodes'].items()}


@pytest.mark.slow
def test_the_benchmark_over_ray_plays_the_same_paths_as_over_the_process_pool(local_ray,
                                                                              tmp_path):
    common = ['--maps', 'thesis:12:4', '--maps', 'rooms:2:4:20', '--policies',
              'greedy,warnsdorff-bt,dqn+safety', '--curve-budgets', '']
    assert bench_main(common + ['--jobs', '2', '--out', str(tmp_path / 'pool')]) == 0
    assert bench_main(common + ['--jobs', '2', '--ray', 'auto', '--out',
                                str(tmp_path / 'ray')]) == 0
    assert paths(tmp_path / 'pool') == paths(tmp_path / 'ray')


@pytest.mark.slow
def test_dagger_labels_over_ray_are_the_labels_of_the_pool(local_ray, tmp_path):
    import numpy as np
    from ccpp_learning.dagger import label_round
    from ccpp_planner.policies.dqn import default_model
    model = default_model()
    pool = label_round(model, 'warnsdorff-rollout', 4, 9, 0.1, jobs=2)
    over_ray = label_round(model, 'warnsdorff-rollout', 4, 9, 0.1, jobs=2, ray='auto')
    for a, b in zip(pool, over_ray):
        assert np.array_equal(a, b, equal_nan=True)
