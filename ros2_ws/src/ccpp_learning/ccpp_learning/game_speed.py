"""ccpp-game-speed: environment steps per second of the batched coverage game on one core.

Steps `--games` games of `--size` x `--size` with random actions, restarting finished games on
fresh thesis maps (as training does), prints a table and writes JSON (`--out`).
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
from ccpp_planner.game.maps import thesis_episodes


def measure(games: int, size: int, steps: int, seed: int = 0) -> dict:
    """Step `games` games `steps` times; return steps per second with and without restarts."""
    pool = thesis_episodes(512, seed, size)
    batch = CoverageGames(games, size, size)
    for game in range(games):
        episode = pool[game % len(pool)]
        batch.reset_game(game, episode.obstacles, episode.start, episode.budget)
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, 4, size=(steps, games))
    next_map = games
    restarts = 0
    step_seconds = 0.0
    began = time.perf_counter()
    for step in range(steps):
        t0 = time.perf_counter()
        _, done, _, _ = batch.step(actions[step])
        step_seconds += time.perf_counter() - t0
        for game in np.flatnonzero(done):
            episode = pool[next_map % len(pool)]
            next_map += 1
            restarts += 1
            batch.reset_game(int(game), episode.obstacles, episode.start, episode.budget)
    total = time.perf_counter() - began
    return {'games': games, 'size': size, 'batched_steps': steps, 'env_steps': steps * games,
            'restarts': restarts,
            'env_steps_per_s_with_restarts': steps * games / total,
            'env_steps_per_s_step_only': steps * games / step_seconds}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-game-speed', description=__doc__.split('\n')[0])
    parser.add_argument('--games', type=int, default=64)
    parser.add_argument('--size', type=int, default=10)
    parser.add_argument('--steps', type=int, default=5000, help='batched steps to time')
    parser.add_argument('--out', type=Path, help='JSON file to write')
    args = parser.parse_args(argv)
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core, as the target says
    result = measure(args.games, args.size, args.steps)
    print('| games | grid | env steps/s (with restarts) | env steps/s (step only) |')
    print('|---|---|---|---|')
    print(f'| {result["games"]} | {args.size} x {args.size} | '
          f'{result["env_steps_per_s_with_restarts"]:,.0f} | '
          f'{result["env_steps_per_s_step_only"]:,.0f} |')
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
