"""ccpp-policy-latency: time one policy step (observation build + forward) on one core.

Plays greedy `dqn` steps (or `--policy NAME`'s) on seeded thesis maps (and optionally larger
gardens) and prints the median, p99 and max of the decision time; writes JSON with --out.

With `--plan-ahead process` (the node's plan worker) or `thread`, a policy that plans ahead is
told each move's cell as the node's run tells it, and the decision is timed with its plan ready,
as on a robot whose move takes longer than the plan. The table then also gives the plan's own
time (from the move's choice until the worker is idle again) and the largest gap, per plan, of
a loop that sleeps 1 ms beside it: what the node's control loop would see. Plans and gaps are
timed on the same core as the decisions.

By default the decisions follow each other at once (warm: the core, its caches and torch's
threads have just run the last one). On a robot a decision comes once a move, after the robot
has driven for about a second. `--idle-ms MS` waits that long between decisions, sleeping 1 ms
at a time as the node's control loop does, for every policy alike (with `--plan-ahead`, the
plan runs in that wait and the wait lasts at least until it is done): the cold figure.
"""

import argparse
from concurrent.futures import Executor, ThreadPoolExecutor
import json
import os
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.registry import make_policy, takes_model
from ccpp_planner.runtime.plan_worker import idle, start_plan_worker


def wait_beside(worker: Optional[Executor], at_least: float = 0.0) -> float:
    """Wait `at_least` seconds and until `worker` is idle, sleeping 1 ms at a time.

    Return the largest gap between two wakes (s).
    """
    # One worker, tasks in order: `idle` is done after every plan handed to it before.
    done = worker.submit(idle) if worker is not None else None
    largest = 0.0
    began = last = time.perf_counter()
    while (done is not None and not done.done()) or last - began < at_least:
        time.sleep(0.001)
        now = time.perf_counter()
        largest, last = max(largest, now - last), now
    return largest


def measure(model: Optional[Path], spec: str, steps: int, policy_name: str = 'dqn',
            worker: Optional[Executor] = None, idle_ms: float = 0.0) -> dict:
    """Return decision-time percentiles (ms) of `policy_name` over `steps` moves.

    `idle_ms` is waited between decisions (a robot's move), the plan ahead's included.
    """
    policy = make_policy(policy_name, **({'model': model} if model and takes_model(policy_name)
                                         else {}))
    times, plans, gaps = [], [], []
    for episode in parse_map_spec(spec):
        rows, cols = episode.obstacles.shape
        game = CoverageGames(1, rows, cols)
        game.reset_game(0, episode.obstacles, episode.start, episode.budget)
        policy.reset(game.known[0], tuple(game.robot[0]), episode.budget)
        while not game.done[0] and len(times) < steps:
            robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
            began = time.perf_counter()
            action = policy.act(game.known[0], robot, int(game.budget_left[0]))
            times.append(time.perf_counter() - began)
            game.step(np.array([action]))
            if worker is not None and policy.plans_ahead and not game.done[0]:
                began = time.perf_counter()
                policy.heading_for((int(game.robot[0, 0]), int(game.robot[0, 1])), worker)
                gaps.append(wait_beside(worker))
                plans.append(time.perf_counter() - began)
                wait_beside(None, idle_ms / 1e3 - plans[-1])
            elif idle_ms > 0 and not game.done[0]:
                wait_beside(None, idle_ms / 1e3)
        if len(times) >= steps:
            break
    ms = 1e3 * np.array(times)
    result = {'maps': spec, 'policy': policy_name, 'steps': len(ms), 'idle_ms': idle_ms,
              'median_ms': float(np.median(ms)), 'p99_ms': float(np.percentile(ms, 99)),
              'max_ms': float(ms.max())}
    if plans:
        result.update(plan_median_ms=1e3 * float(np.median(plans)),
                      plan_p99_ms=1e3 * float(np.percentile(plans, 99)),
                      plan_max_ms=1e3 * float(np.max(plans)),
                      gap_p99_ms=1e3 * float(np.percentile(gaps, 99)),
                      gap_max_ms=1e3 * float(np.max(gaps)))
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-policy-latency',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--model', type=Path, help='TorchScript policy (default: shipped)')
    parser.add_argument('--policy', default='dqn', help='registered policy (default dqn)')
    parser.add_argument('--maps', action='append', default=[],
                        help='map specs (default thesis:200:99 and garden:5:99:32)')
    parser.add_argument('--steps', type=int, default=5000)
    parser.add_argument('--plan-ahead', choices=['process', 'thread'],
                        help="plan ahead on the node's worker process, or on a thread")
    parser.add_argument('--idle-ms', type=float, default=0.0,
                        help='wait between decisions, as a robot drives its move (default 0: '
                        'back to back)')
    parser.add_argument('--out', type=Path)
    args = parser.parse_args(argv)
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    worker: Optional[Executor] = None
    if args.plan_ahead == 'process':
        worker = start_plan_worker()  # spawned after the affinity is set: the same core
    elif args.plan_ahead == 'thread':
        worker = ThreadPoolExecutor(max_workers=1)
    try:
        results = [measure(args.model, spec, args.steps, args.policy, worker, args.idle_ms)
                   for spec in (args.maps or ['thesis:200:99', 'garden:5:99:32'])]
    finally:
        if worker is not None:
            worker.shutdown()
    print('| maps | policy | steps | idle ms | median ms | p99 ms | max ms |' + (
        ' plan median ms | plan p99 ms | gap p99 ms | gap max ms |' if worker else ''))
    print('|---|---|---|---|---|---|---|' + ('---|---|---|---|' if worker else ''))
    for r in results:
        row = (f'| {r["maps"]} | {r["policy"]} | {r["steps"]} | {r["idle_ms"]:g} | '
               f'{r["median_ms"]:.3f} | {r["p99_ms"]:.3f} | {r["max_ms"]:.3f} |')
        if worker:
            row += (f' {r["plan_median_ms"]:.1f} | {r["plan_p99_ms"]:.1f} | '
                    f'{r["gap_p99_ms"]:.1f} | {r["gap_max_ms"]:.1f} |' if 'plan_p99_ms' in r
                    else ' - | - | - | - |')
        print(row)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
