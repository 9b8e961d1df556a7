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
"""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing

READY_TIMEOUT = 60.0
'Seconds the worker may take to start and import its planners.'


def _ready() -> bool:
    """Import what the plans need, so that the first plan does not pay for it."""
    import ccpp_planner.policies.tour  # noqa: F401  (scipy, elkai)
    return True


def idle() -> bool:
    """Do nothing: a task that ends after every plan handed to the worker before it."""
    return True


def start_plan_worker() -> ProcessPoolExecutor:
    """Start the worker process and wait until it can plan; raise RuntimeError if it cannot."""
    worker = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context('spawn'))
    try:
        worker.submit(_ready).result(timeout=READY_TIMEOUT)
    except Exception as error:
        worker.shutdown(wait=False, cancel_futures=True)
        raise RuntimeError(f'the plan worker did not start: {error!r}') from error
    return worker
