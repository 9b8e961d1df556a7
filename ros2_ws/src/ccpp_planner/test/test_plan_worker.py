"""The plan worker process: started again when it dies, a bounded number of times."""

from concurrent.futures.process import BrokenProcessPool
import os
import signal
import time

import pytest

from ccpp_planner.runtime.plan_worker import idle, start_plan_worker


def wait_for(condition, limit: float = 60.0) -> bool:
    end = time.monotonic() + limit
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def kill(worker) -> int:
    """SIGKILL the worker's process and hand it a plan, which finds the pool broken."""
    pid = worker.pid
    os.kill(pid, signal.SIGKILL)
    with pytest.raises(BrokenProcessPool):
        worker.submit(idle).result(timeout=30)
    return pid


def test_a_killed_worker_is_started_again_and_plans_ahead_once_it_is_ready():
    worker = start_plan_worker()
    try:
        first = kill(worker)
        assert worker.deaths == 1 and 'died' in worker.failure
        assert wait_for(lambda: worker.pid is not None), worker.failure
        assert worker.pid != first and not worker.restarting and worker.restarts_left == 2
        assert worker.submit(idle).result(timeout=30) is True
        second = kill(worker)  # each death counts once, however many plans report it
        assert wait_for(lambda: worker.pid is not None) and worker.pid not in (first, second)
        assert worker.deaths == 2 and worker.restarts_left == 1
    finally:
        worker.shutdown()


def test_a_worker_whose_restarts_are_spent_stays_down_and_the_plans_fail_fast():
    worker = start_plan_worker(restarts=0)
    try:
        kill(worker)
        assert worker.deaths == 1 and worker.pid is None and not worker.restarting
        time.sleep(0.5)
        assert worker.pid is None
        with pytest.raises(RuntimeError):  # what a policy's heading_for catches: it plans itself
            worker.submit(idle)
    finally:
        worker.shutdown()


def test_a_worker_that_was_shut_down_is_not_started_again():
    worker = start_plan_worker()
    pid = worker.pid
    worker.shutdown()
    with pytest.raises(RuntimeError):
        worker.submit(idle)
    assert worker.deaths == 0 and not worker.restarting
    with pytest.raises(ProcessLookupError):  # shutdown waited for the process: it is gone
        os.kill(pid, 0)
