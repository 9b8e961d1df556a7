"""ccpp-policy-latency: decisions timed back to back, or after the wait a robot's move takes."""

import time

from ccpp_learning.policy_latency import measure, wait_beside


def test_the_wait_between_decisions_lasts_at_least_as_asked_and_sleeps_in_short_steps():
    began = time.perf_counter()
    gap = wait_beside(None, 0.05)
    assert time.perf_counter() - began >= 0.05
    assert gap < 0.04, 'it sleeps 1 ms at a time, as the control loop does'


def test_every_policy_is_timed_after_the_same_idle_wait():
    for policy in ('dqn', 'warnsdorff-bt'):
        began = time.perf_counter()
        result = measure(None, 'thesis:1:99', 10, policy, idle_ms=20.0)
        assert result['steps'] == 10 and result['idle_ms'] == 20.0
        assert time.perf_counter() - began >= 9 * 0.020  # no wait after the last move
        assert 0 < result['median_ms'] <= result['p99_ms'] <= result['max_ms']
