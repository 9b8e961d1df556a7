"""Fan calls of one function out over a local process pool or a Ray cluster; results in order.

The benchmark (`ccpp-bench --jobs N`), DAgger's labelling and ccpp-train-scale's labelling call
`FanOut.run`. The local pool is the default. With `ray`:

* `auto` joins the Ray cluster this machine belongs to (or the instance this process already
  started with `ray.init`);
* `local` starts a Ray instance on this machine with `jobs` CPUs;
* anything else is a cluster address (`ray://head:10001` or `head:6379`).

Every task is independent and seeded by its arguments, so the results are the same with either
engine and any number of workers (a test compares the paths).
"""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing
from typing import Any, Callable, List, Optional, Sequence


class FanOut:
    """Run `function(*args)` for each argument tuple in this process, a pool, or over Ray."""

    def __init__(self, jobs: int = 1, ray: Optional[str] = None) -> None:
        self.jobs, self.ray = jobs, ray
        self.pool: Optional[ProcessPoolExecutor] = None
        if ray:
            import ray as ray_module  # imported only when asked for: a cluster's dependency
            if not ray_module.is_initialized():
                if ray == 'local':
                    ray_module.init(num_cpus=jobs, include_dashboard=False)
                else:
                    ray_module.init(address=ray, include_dashboard=False)
            self._ray = ray_module
        elif jobs > 1:
            # spawn, not fork: the parent may already hold torch and its thread pools.
            self.pool = ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context('spawn'))

    @property
    def parallel(self) -> bool:
        """Return whether calls leave this process."""
        return bool(self.ray) or self.pool is not None

    def run(self, function: Callable, arguments: Sequence[tuple]) -> List[Any]:
        """Return [function(*a) for a in arguments], computed wherever this fan-out runs."""
        if self.ray:
            remote = self._ray.remote(function)
            return self._ray.get([remote.remote(*a) for a in arguments])
        if self.pool is not None:
            futures = [self.pool.submit(function, *a) for a in arguments]
            return [future.result() for future in futures]
        return [function(*a) for a in arguments]

    def submit_all(self, function: Callable,
                   arguments: Sequence[tuple]) -> List[Callable[[], Any]]:
        """Start every call; return one getter per call, in order (for progress bars)."""
        if self.ray:
            remote = self._ray.remote(function)
            refs = [remote.remote(*a) for a in arguments]
            return [lambda ref=ref: self._ray.get(ref) for ref in refs]
        if self.pool is not None:
            futures = [self.pool.submit(function, *a) for a in arguments]
            return [future.result for future in futures]
        return [lambda a=a: function(*a) for a in arguments]

    def close(self) -> None:
        """Stop the pool (a Ray instance is left to whoever started it, or to exit)."""
        if self.pool is not None:
            self.pool.shutdown()
            self.pool = None
