"""ccpp-demo: the whole suite in a closed loop on the bundled garden, recorded and reported.

sim_node (robot + ZED) -> perception_node -> planner_node (shipped DQN) -> cmd_vel -> sim_node,
each its own process; ccpp-record records the run to an MCAP bag. The report folder gets
map_and_path.png (the garden, the obstacles found, the driven path), coverage_over_time.png and
summary.json (coverage, moves, revisits, budget, duration, where the bag is).
"""

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ccpp_sim.closed_loop import load_config, start_nodes, stop_nodes
from ccpp_sim.world import SimWorld

# The raw clouds (4.6 MB/s at 320 x 180, 5 Hz) only with --record-cloud.
RECORDED = ['/odom', '/cmd_vel', '/coverage_status', '/coverage_map', '/coverage_path',
            '/perception/occupancy_grid']
CLOUD = '/zed/zed_node/point_cloud/cloud_registered'


def share(package: str) -> Path:
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory(package))


def watch_status(domain: int, timeout: float, statuses: list) -> None:
    """Collect CoverageStatus until the run is done or `timeout` seconds pass."""
    import rclpy
    from ccpp_msgs.msg import CoverageStatus
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('ccpp_demo_monitor', context=context)
    began = time.monotonic()
    node.create_subscription(CoverageStatus, '/coverage_status',
                             lambda s: statuses.append((time.monotonic() - began, s)),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    last_print = 0.0
    try:
        while time.monotonic() - began < timeout:
            executor.spin_once(timeout_sec=0.1)
            if statuses and time.monotonic() - last_print > 5.0:
                last_print = time.monotonic()
                s = statuses[-1][1]
                print(f'  {statuses[-1][0]:5.0f} s  coverage {100 * s.coverage_ratio:5.1f} %  '
                      f'moves {s.moves_made}  budget left {s.budget_left}', flush=True)
            if statuses and statuses[-1][1].state == CoverageStatus.STATE_DONE:
                break
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


def write_report(out: Path, world: SimWorld, state_file: Path, statuses: list, bag: Path,
                 duration: float, sim_log: Path) -> dict:
    """Draw the figures and write summary.json; return the summary."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from ccpp_planner.game.coverage_game import reachable_cells
    from ccpp_planner.game.grid import OBSTACLE, UNKNOWN, VISITED
    saved = np.load(state_file)
    states, path = saved['states'], saved['path']
    budget, moves, revisits, _ = (int(v) for v in saved['counters'])
    start = tuple(int(v) for v in path[0])
    reachable = reachable_cells(world.obstacles, start)
    covered = int(((states == VISITED) & reachable).sum())
    entered_obstacle = any(world.obstacles[tuple(cell)] for cell in path)
    collisions = sim_log.read_text().count('touched an obstacle') if sim_log.is_file() else 0

    figure, axis = plt.subplots(figsize=(5.5, 5.5))
    image = np.ones(states.shape + (3,))
    image[states == UNKNOWN] = (0.75, 0.75, 0.75)
    image[states == VISITED] = (0.70, 0.90, 0.70)
    image[states == OBSTACLE] = (0.85, 0.35, 0.30)
    image[world.obstacles & (states != OBSTACLE)] = (0.2, 0.2, 0.2)
    if 'keepout' in saved.files:  # keep-out zones: hatched purple, neither obstacle nor owed
        image[saved['keepout']] = (0.62, 0.45, 0.80)
    c = world.cell_size
    # Row 0 is the +y edge (ccpp_planner.game.grid): drawn on top, y grows upwards.
    rows = states.shape[0]
    axis.imshow(image, origin='upper', extent=(0, states.shape[1] * c, 0, rows * c),
                interpolation='nearest')
    for row, col in zip(*np.nonzero(world.obstacles)):
        axis.add_patch(plt.Rectangle((col * c, (rows - 1 - row) * c), c, c, fill=False,
                                     edgecolor='black', linewidth=1.5))
    xy = np.array([world.centre_of((int(r), int(k))) for r, k in path])
    axis.plot(xy[:, 0], xy[:, 1], '-', color='tab:blue', linewidth=1.2, label='driven path')
    axis.plot(*xy[0], 'o', color='tab:green', label='start')
    axis.plot(*xy[-1], 's', color='tab:red', label='end')
    axis.set_xlabel('x in odom (m)')
    axis.set_ylabel('y in odom (m)')
    axis.set_title(f'{100 * covered / reachable.sum():.1f} % covered in {moves} moves '
                   f'(red: obstacles found, black outline: true obstacles)', fontsize=8)
    axis.legend(fontsize=7, loc='upper right')
    figure.tight_layout()
    figure.savefig(out / 'map_and_path.png', dpi=120)
    plt.close(figure)

    figure, axis = plt.subplots(figsize=(6, 3.2))
    axis.plot([t for t, _ in statuses], [100 * s.coverage_ratio for _, s in statuses])
    axis.set_xlabel('time (s)')
    axis.set_ylabel("planner's coverage ratio (%)")
    axis.set_ylim(0, 101)
    axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(out / 'coverage_over_time.png', dpi=120)
    plt.close(figure)

    last = statuses[-1][1] if statuses else None
    says_complete = bool(last is not None and last.complete)
    truly_complete = covered == int(reachable.sum())
    summary = {
        'coverage_of_reachable_cells': covered / int(reachable.sum()),
        'planner_says_complete': says_complete,
        'claim_matches_ground_truth': says_complete == truly_complete,
        'covered_cells': covered, 'reachable_cells': int(reachable.sum()),
        'planner_coverage_ratio': float(statuses[-1][1].coverage_ratio) if statuses else 0.0,
        'final_state': int(statuses[-1][1].state) if statuses else None,
        'final_reason': statuses[-1][1].reason if statuses else '',
        'moves': moves, 'revisits': revisits, 'budget': budget,
        'duration_s': duration, 'entered_an_obstacle_cell': bool(entered_obstacle),
        'sim_collisions_logged': collisions, 'bag': str(bag),
    }
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
    if says_complete != truly_complete:
        print(f'ccpp-demo: the planner says {"complete" if says_complete else "not complete"}, '
              f'but the simulator counts {covered} of {int(reachable.sum())} reachable cells '
              'covered', file=sys.stderr)
    return summary


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-demo', description=__doc__.split('\n')[0])
    parser.add_argument('--out', type=Path, default=Path('out/demo'))
    parser.add_argument('--timeout', type=float, default=300.0, help='seconds before giving up')
    parser.add_argument('--config', type=Path, help='closed-loop YAML (default: bundled)')
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 42)))
    parser.add_argument('--record-cloud', action='store_true',
                        help='record the ZED clouds too (large: about 4.6 MB/s)')
    args = parser.parse_args(argv)
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    config = load_config(args.config or share('ccpp_sim') / 'config' / 'closed_loop.yaml')
    world_file = Path(config['sim_node']['world'])
    if not world_file.is_absolute():
        world_file = share('ccpp_sim') / 'worlds' / world_file
    config['sim_node']['world'] = str(world_file)
    state_file = out / 'run_state.npz'
    state_file.unlink(missing_ok=True)
    config['planner_node']['state_file'] = str(state_file)
    bag = out / 'bag'
    if bag.exists():
        import shutil
        shutil.rmtree(bag)
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    print(f'closed loop on {world_file.name} in ROS domain {args.domain}; logs in {out}')
    processes = start_nodes(config, out / 'logs', env)
    topics = RECORDED + ([CLOUD] if args.record_cloud else [])
    recorder = subprocess.Popen([sys.executable, '-m', 'ccpp_sim.record', *topics,
                                 '--out', str(bag)], env=env,
                                stdout=open(out / 'logs' / 'record.log', 'w'),
                                stderr=subprocess.STDOUT)
    statuses: list = []
    began = time.monotonic()
    try:
        watch_status(args.domain, args.timeout, statuses)
    finally:
        duration = time.monotonic() - began
        recorder.send_signal(signal.SIGINT)
        try:
            recorder.wait(timeout=20)
        except subprocess.TimeoutExpired:
            recorder.kill()
        codes = stop_nodes(processes)
    world = SimWorld.from_file(world_file, float(config['sim_node'].get('cell_size', 0.5)))
    if not state_file.is_file():
        print(f'ccpp-demo: the planner saved no run ({codes}); see {out / "logs"}',
              file=sys.stderr)
        return 1
    summary = write_report(out, world, state_file, statuses, bag, duration,
                           out / 'logs' / 'sim_node.log')
    print(json.dumps(summary, indent=2))
    print(f'report: {out} (map_and_path.png, coverage_over_time.png, summary.json); '
          f'bag: {bag}')
    return 0 if statuses else 1


if __name__ == '__main__':
    sys.exit(main())
