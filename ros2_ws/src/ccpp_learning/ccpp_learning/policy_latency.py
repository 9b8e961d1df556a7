"""ccpp-policy-latency: time one policy step (observation build + TorchScript forward) on one core.

Plays greedy `dqn` steps on seeded thesis maps (and optionally larger gardens) and prints the
median, p99 and max of the decision time; writes JSON with --out.
"""

import argparse
import json
import os
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.dqn import DqnPolicy


def measure(model: Optional[Path], spec: str, steps: int) -> dict:
    """Return decision-time percentiles (ms) of the dqn policy over `steps` moves."""
    policy = DqnPolicy(model, 'ccpp')
    times = []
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
        if len(times) >= steps:
            break
    ms = 1e3 * np.array(times)
    return {'maps': spec, 'steps': len(ms), 'median_ms': float(np.median(ms)),
            'p99_ms': float(np.percentile(ms, 99)), 'max_ms': float(ms.max())}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-policy-latency',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--model', type=Path, help='TorchScript policy (default: shipped)')
    parser.add_argument('--maps', action='append', default=[],
                        help='map specs (default thesis:200:99 and garden:5:99:32)')
    parser.add_argument('--steps', type=int, default=5000)
    parser.add_argument('--out', type=Path)
    args = parser.parse_args(argv)
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    results = [measure(args.model, spec, args.steps)
               for spec in (args.maps or ['thesis:200:99', 'garden:5:99:32'])]
    print('| maps | steps | median ms | p99 ms | max ms |')
    print('|---|---|---|---|---|')
    for r in results:
        print(f'| {r["maps"]} | {r["steps"]} | {r["median_ms"]:.3f} | {r["p99_ms"]:.3f} | '
              f'{r["max_ms"]:.3f} |')
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
