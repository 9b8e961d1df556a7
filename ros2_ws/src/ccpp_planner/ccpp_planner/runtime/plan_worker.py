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
on a 64 x 64 map). `PlanWorker.failure` then says what happened, so that the run can report it
once and the node show it in its diagnostics; the worker is not restarted.
"""

from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import multiprocessing
import os
from typing import Optional

READY_TIMEOUT = 60.0
'Seconds the worker may take to start and import its planners.'


def _ready() -> int:
    """Import what the plans need, so that the first plan does not pay for it; return the pid."""
    import ccpp_planner.policies.tour  # noqa: F401  (scipy, elkai)
    return os.getpid()


def idle() -> bool:
    """Do nothing: a task that ends after every plan handed to the worker before it."""
    return True


class PlanWorker(Executor):
    """The worker process, and whether it died: an `Executor` whose `failure` says how it broke."""

    def __init__(self) -> None:
        self.pool = ProcessPoolExecutor(max_workers=1,
                                        mp_context=multiprocessing.get_context('spawn'))
        self.failure: Optional[str] = None
        'None while the process lives; once it died, what the pool said.'
        self.pid: Optional[int] = None
        'The process id, once started (start_plan_worker).'

    def submit(self, fn, /, *args, **kwargs) -> Future:
        try:
            future = self.pool.submit(fn, *args, **kwargs)
        except BrokenProcessPool as error:
            self._failed(error)
            raise
        future.add_done_callback(self._watch)
        return future

    def _watch(self, future: Future) -> None:
        if not future.cancelled() and isinstance(future.exception(), BrokenProcessPool):
            self._failed(future.exception())

    def _failed(self, error: Optional[BaseException]) -> None:
        if self.failure is None:
            self.failure = f'the plan worker process died ({error})'

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self.pool.shutdown(wait=wait, cancel_futures=cancel_futures)


def start_plan_worker() -> PlanWorker:
    """Start the worker process and wait until it can plan; raise RuntimeError if it cannot."""
    worker = PlanWorker()
    try:
        worker.pid = worker.submit(_ready).result(timeout=READY_TIMEOUT)
    except Exception as error:
        worker.shutdown(wait=False, cancel_futures=True)
        raise RuntimeError(f'the plan worker did not start: {error!r}') from error
    return worker
