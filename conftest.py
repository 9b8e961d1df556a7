"""Shared pytest fixtures: a private rclpy Context and executor per test, ROS domain isolation."""

import itertools
import os
import signal
import subprocess
import time
from typing import Callable, Iterator, List

import pytest

# In-process tests talk to themselves only: no discovery traffic leaves the process. This also
# avoids a Fast DDS teardown deadlock seen during discovery (shared/docs/ENVIRONMENT.md).
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'

_domain_ids = itertools.count((os.getpid() * 7) % 80)
# Under pytest-xdist each worker takes the ids of its own residue, so that two tests running at
# once in two workers never share a domain.
_WORKER = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:])
_WORKERS = int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1'))


def fresh_domain_id() -> int:
    """Return a ROS domain id not used by another test of this run (10..99)."""
    return 10 + _WORKER + _WORKERS * (next(_domain_ids) % (90 // _WORKERS))


class RosHarness:
    """One test's rclpy world: its own Context, executor and nodes, torn down in the safe order."""

    def __init__(self, domain_id: int = 0) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: List = []

    def node(self, name: str, **kwargs):
        """Create a plain rclpy node on this test's context and add it to the executor."""
        from rclpy.node import Node
        return self.add(Node(name, context=self.context, **kwargs))

    def add(self, node):
        """Add a node built on this harness's context to the executor."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 5.0) -> bool:
        """Spin the executor until `predicate()` holds or `timeout` seconds pass."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        """Spin for a fixed time (to let timers run), not as synchronisation."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        import rclpy
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def ros() -> Iterator[RosHarness]:
    """Give the test a private rclpy Context + SingleThreadedExecutor, isolated to this process."""
    harness = RosHarness()
    yield harness
    harness.close()


@pytest.fixture
def ros_domain(monkeypatch) -> Iterator[int]:
    """Give a test that spans processes a fresh ROS domain id; its children see each other."""
    domain_id = fresh_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    yield domain_id


@pytest.fixture
def ros_multiprocess(ros_domain) -> Iterator[RosHarness]:
    """Give a harness on the test's own domain whose nodes discover other processes here."""
    harness = RosHarness(domain_id=ros_domain)
    yield harness
    harness.close()


@pytest.fixture
def processes() -> Iterator[List[subprocess.Popen]]:
    """Collect the processes a test starts; interrupt, then kill, each at teardown."""
    started: List[subprocess.Popen] = []
    yield started
    for process in started:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    for process in started:
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@pytest.fixture
def study_script() -> Callable[[str], object]:
    """Return a loader of a study script of `scripts/` by name, as a module (not a package)."""
    import importlib.util
    from pathlib import Path

    def load(name: str) -> object:
        path = Path(__file__).resolve().parent / 'scripts' / f'{name}.py'
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    return load
