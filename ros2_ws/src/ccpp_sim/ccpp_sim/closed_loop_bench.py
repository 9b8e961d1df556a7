"""ccpp-closed-loop-bench: many closed-loop runs on one world, each checked against the truth.

    ccpp-closed-loop-bench --runs 20 --out out/closed-loop.json

Each run starts sim_node (noise seed = run number), perception_node and planner_node as
processes, waits until the planner says done (or `--timeout`), stops them and compares the
planner's saved map with the simulator's world: reachable cells covered, free cells the planner
took as obstacles (false obstacles, with where they are), and whether the planner's "complete"
matches the truth. Prints a table and writes JSON.
"""

import argparse
import json
import os
from pathlib import Path
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_sim.closed_loop import load_config, start_nodes, stop_nodes
from ccpp_sim.demo import share, watch_status
from ccpp_sim.world import SimWorld


def check_run(world: SimWorld, state_file: Path) -> Dict:
    """Compare a planner's saved run with the world; return the figures of one run."""
    from ccpp_planner.game.coverage_game import reachable_cells
    from ccpp_planner.game.grid import OBSTACLE, VISITED
    saved = np.load(state_file)
    states, path = saved['states'], saved['path']
    start = (int(path[0][0]), int(path[0][1]))
    reachable = reachable_cells(world.obstacles, start)
    false_obstacles = np.argwhere(reachable & (states == OBSTACLE))
    return {'covered': int(((states == VISITED) & reachable).sum()),
            'reachable': int(reachable.sum()),
            'false_obstacle_cells': [[int(r), int(c)] for r, c in false_obstacles],
            'moves': int(saved['counters'][1]),
            'entered_obstacle': bool(any(world.obstacles[tuple(cell)] for cell in path))}


def run_once(config: Dict, world: SimWorld, seed: int, out: Path, domain: int,
             timeout: float) -> Dict:
    """One closed-loop run with sim noise seed `seed`; return its figures."""
    folder = out / f'run-{seed:02d}'
    folder.mkdir(parents=True, exist_ok=True)
    state_file = folder / 'run_state.npz'
    state_file.unlink(missing_ok=True)
    config = {name: dict(values) for name, values in config.items()}
    config['sim_node']['seed'] = seed
    config['planner_node']['state_file'] = str(state_file)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    processes = start_nodes(config, folder, env)
    statuses: List = []
    began = time.monotonic()
    try:
        watch_status(domain, timeout, statuses)
    finally:
        seconds = time.monotonic() - began
        codes = stop_nodes(processes)
    result = {'seed': seed, 'seconds': round(seconds, 1), 'exit_codes': codes}
    last = statuses[-1][1] if statuses else None
    result['reason'] = last.reason if last else 'no status'
    result['planner_says_complete'] = bool(last and last.reason == 'complete')
    if state_file.is_file():
        result.update(check_run(world, state_file))
    result['all_covered'] = result.get('covered', -1) == result.get('reachable', 0)
    result['claim_matches_truth'] = result['planner_says_complete'] == result['all_covered']
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-closed-loop-bench',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--runs', type=int, default=20)
    parser.add_argument('--first-seed', type=int, default=0)
    parser.add_argument('--timeout', type=float, default=240.0, help='seconds a run may take')
    parser.add_argument('--config', type=Path, help='closed-loop YAML (default: bundled)')
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 43)))
    parser.add_argument('--out', type=Path, default=Path('out/closed-loop.json'))
    args = parser.parse_args(argv)
    config = load_config(args.config or share('ccpp_sim') / 'config' / 'closed_loop.yaml')
    world_file = Path(config['sim_node']['world'])
    if not world_file.is_absolute():
        world_file = share('ccpp_sim') / 'worlds' / world_file
    config['sim_node']['world'] = str(world_file)
    world = SimWorld.from_file(world_file, float(config['sim_node'].get('cell_size', 0.5)))
    folder = args.out.with_suffix('')
    results = []
    print('| seed | covered / reachable | false obstacle cells | planner says | moves | s |')
    print('|---|---|---|---|---|---|')
    for seed in range(args.first_seed, args.first_seed + args.runs):
        r = run_once(config, world, seed, folder.resolve(), args.domain, args.timeout)
        results.append(r)
        print(f'| {seed} | {r.get("covered", "–")} / {r.get("reachable", "–")} | '
              f'{r.get("false_obstacle_cells", "–")} | {r["reason"]} | {r.get("moves", "–")} | '
              f'{r["seconds"]:.0f} |', flush=True)
    summary = {'runs': len(results), 'world': str(world_file),
               'all_covered': sum(r['all_covered'] for r in results),
               'with_false_obstacles': sum(bool(r.get('false_obstacle_cells')) for r in results),
               'claims_matching_truth': sum(r['claim_matches_truth'] for r in results),
               'entered_obstacle': sum(bool(r.get('entered_obstacle')) for r in results)}
    print(f'\n{summary["all_covered"]} of {summary["runs"]} runs covered every reachable cell; '
          f'{summary["with_false_obstacles"]} had false obstacles; the planner\'s claim matched '
          f'the truth in {summary["claims_matching_truth"]}; '
          f'{summary["entered_obstacle"]} entered an obstacle cell')
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({'command': 'ccpp-closed-loop-bench ' + ' '.join(
        sys.argv[1:] if argv is None else argv), 'summary': summary, 'runs': results}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
