"""The Gymnasium environment passes the env checker and is reproducible from its seed."""

from gymnasium.utils.env_checker import check_env
import numpy as np

from ccpp_learning.env import CoverageEnv


def test_environment_passes_the_gymnasium_env_checker():
    check_env(CoverageEnv(), skip_render_check=True)


def test_same_seed_gives_the_same_game():
    first, _ = CoverageEnv().reset(seed=11)
    second, _ = CoverageEnv().reset(seed=11)
    assert (first['known_map'] == second['known_map']).all()
    assert (first['robot'] == second['robot']).all()


def test_episode_terminates_within_the_budget():
    env = CoverageEnv(budget_range=(20, 20))
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for step in range(1, 21):
        _, _, terminated, truncated, info = env.step(int(rng.integers(4)))
        if terminated:
            break
    assert terminated and not truncated and info['moves'] == step <= 20
