"""The plan worker: one process that makes a policy's next plan while the robot drives a move.

A policy that plans ahead (`Policy.plans_ahead`, a known-tour planned late or a ccpp v4 network
whose tour feature is so planned) hands its next decision's plan to this worker in
`heading_for`; the decision then finds it ready and costs the network only.

A process, not a thread: a known-tour plan holds the interpreter for its whole length (LKH-3
through elkai and scipy's graph search do not release it). On one core, beside a thread
planning v4's tours on 64 x 64 gardens, a loop that sleeps 1 ms stalled for up to 159 ms (p99
102 ms), three control periods at 20 Hz; beside this process, 6.3 ms at most
(`taskset -c 0 ccpp-policy-latency --model ccpp_v4_tour.pt --maps garden:3:99:64 --plan-ahead
thread|process`, docs/benchmark.md "The plan worker").

The process is started with `spawn`, never `fork`: the node's process runs DDS threads that a
fork would copy mid-state. So, as for any spawned process, a script that starts the worker
needs the `if __name__ == '__main__':` guard; the node's entry point has it.

If the process dies (killed, out of memory), the policy makes each plan in the decision itself,
as without a worker: the moves stay the same, a decision costs a plan again (about 100 ms at p99
on a 64 x 64 map). `PlanWorker` then starts a fresh process on a thread of its own, off the
control loop, and the plans are made ahead again once it is ready (a second or two: the spawn
and the planners' imports). It does so `restarts` times in a run (3 by default), so that a
process that dies at every start (the memory it needs is not there) does not start forever.
`failure`, `deaths` and `pid` say what happened, so that the run can report each death and
each return and the node show them in its diagnostics.
"""

from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import multiprocessing
import os
import threading
from typing import Optional

READY_TIMEOUT = 60.0
'Seconds the worker may take to start and import its planners.'
RESTARTS = 3
'Times a dead worker is started again in one run; after that, every plan is made in the decision.'


def _ready() -> int:
    """Import what the plans need, so that the first plan does not pay for it; return the pid."""
    import ccpp_planner.policies.tour  # noqa: F401  (scipy, elkai)
    return os.getpid()


def idle() -> bool:
    """Do nothing: a task that ends after every plan handed to the worker before it."""
    return True


def _new_pool() -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context('spawn'))


class PlanWorker(Executor):
    """The worker process, restarted when it dies: an `Executor` that says how it broke."""

    def __init__(self, restarts: int = RESTARTS) -> None:
        self.pool = _new_pool()
        self.failure: Optional[str] = None
        'None until the process first died; then what the pool said of its last death.'
        self.deaths = 0
        'How many times a worker process died in this run.'
        self.restarts_left = restarts
        self.pid: Optional[int] = None
        'The process id while a worker process is ready (start_plan_worker); None while dead.'
        self.restarting = False
        'Whether a fresh process is being started.'
        self._lock = threading.Lock()
        self._closed = False

    def submit(self, fn, /, *args, **kwargs) -> Future:
        pool = self.pool
        try:
            future = pool.submit(fn, *args, **kwargs)
        except BrokenProcessPool as error:
            self._failed(pool, error)
            raise
        future.add_done_callback(lambda done: self._watch(pool, done))
        return future

    def _watch(self, pool: ProcessPoolExecutor, future: Future) -> None:
        if not future.cancelled() and isinstance(future.exception(), BrokenProcessPool):
            self._failed(pool, future.exception())

    def _failed(self, pool: ProcessPoolExecutor, error: Optional[BaseException]) -> None:
        """Count `pool`'s death once (its every plan reports it) and start a fresh process."""
        with self._lock:
            if pool is not self.pool or self.pid is None or self._closed:
                return  # a death already counted, or the worker is being shut down
            self.failure = f'the plan worker process died ({error})'
            self.deaths += 1
            self.pid = None
            if self.restarts_left <= 0:
                return
            self.restarts_left -= 1
            self.restarting = True
        threading.Thread(target=self._restart, name='plan worker restart', daemon=True).start()

    def _restart(self) -> None:
        """Start fresh processes until one is ready or the restarts are spent (a thread's)."""
        while True:
            pool = _new_pool()
            try:
                pid = pool.submit(_ready).result(timeout=READY_TIMEOUT)
            except Exception as error:
                pool.shutdown(wait=False, cancel_futures=True)
                with self._lock:
                    self.failure = f'the plan worker process did not start again ({error!r})'
                    self.deaths += 1
                    if self.restarts_left <= 0 or self._closed:
                        self.restarting = False
                        return
                    self.restarts_left -= 1
                continue
            with self._lock:
                old, closed = self.pool, self._closed
                if not closed:
                    self.pool, self.pid = pool, pid
                self.restarting = False
            (pool if closed else old).shutdown(wait=False, cancel_futures=True)
            return

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._lock:
            self._closed = True
        self.pool.shutdown(wait=wait, cancel_futures=cancel_futures)


def start_plan_worker(restarts: int = RESTARTS) -> PlanWorker:
    """Start the worker process and wait until it can plan; raise RuntimeError if it cannot."""
    worker = PlanWorker(restarts)
    try:
        worker.pid = worker.submit(_ready).result(timeout=READY_TIMEOUT)
    except Exception as error:
        worker.shutdown(wait=False, cancel_futures=True)
        raise RuntimeError(f'the plan worker did not start: {error!r}') from error
    return worker
