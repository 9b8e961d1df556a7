"""ccpp-soak: play the recorded run N times through perception_node and planner_node.

Reports the resident memory of both nodes before and after, the clouds played against the grids
perception published, and the odometry messages played against those the planner's side saw;
prints a table and writes JSON (--out).
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import time
from typing import Optional, Sequence

from ccpp_sim.closed_loop import executable, ros_arguments

PLANNER = {'map_rows': 8, 'map_cols': 8, 'map_origin_x': 0.0, 'map_origin_y': 0.0,
           'autostart': True, 'budget': 100000, 'use_sim_time': True}  # the bag's --clock


def rss_mb(pid: int) -> float:
    """Return the resident set size of a process in MiB (Linux /proc)."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return float('nan')


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-soak', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path)
    parser.add_argument('--passes', type=int, default=20)
    parser.add_argument('--out', type=Path)
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 77)))
    args = parser.parse_args(argv)
    import rclpy
    from nav_msgs.msg import OccupancyGrid, Odometry
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    nodes = {name: subprocess.Popen([executable(name)] + ros_arguments(parameters), env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for name, parameters in (('perception_node', {}), ('planner_node', PLANNER))}
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=args.domain)
    monitor = rclpy.create_node('ccpp_soak', context=context)
    counts = {'grids': 0, 'odom': 0}
    monitor.create_subscription(OccupancyGrid, 'perception/occupancy_grid',
                                lambda m: counts.__setitem__('grids', counts['grids'] + 1), 50)
    monitor.create_subscription(Odometry, '/odom',
                                lambda m: counts.__setitem__('odom', counts['odom'] + 1), 1000)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(monitor)
    end = time.monotonic() + 5
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    before = {name: rss_mb(p.pid) for name, p in nodes.items()}
    player = subprocess.Popen([sys.executable, '-m', 'ccpp_sim.play', str(args.bag), '--loop',
                               '--loops', str(args.passes), '--no-progress', '--clock',
                               '--topics', '/zed/zed_node/point_cloud/cloud_registered',
                               '/odom'], env=env, stdout=subprocess.PIPE, text=True)
    began = time.monotonic()
    while player.poll() is None:
        executor.spin_once(timeout_sec=0.1)
    end = time.monotonic() + 3
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    after = {name: rss_mb(p.pid) for name, p in nodes.items()}
    played = {}
    for line in player.stdout.read().splitlines():
        if ': ' in line and line.endswith('messages published'):
            topic, rest = line.split(': ', 1)
            played[topic] = int(rest.split()[0])
    for process in nodes.values():
        process.send_signal(2)
    slow = []
    for name, process in nodes.items():
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:  # never leave a node behind
            slow.append(name)
            process.kill()
            process.wait()
    executor.shutdown()
    monitor.destroy_node()
    rclpy.shutdown(context=context)
    clouds = played.get('/zed/zed_node/point_cloud/cloud_registered', 0)
    result = {'passes': args.passes, 'seconds': time.monotonic() - began,
              'rss_mb_before': before, 'rss_mb_after': after,
              'clouds_played': clouds, 'grids_published': counts['grids'],
              'odom_played': played.get('/odom', 0), 'odom_received': counts['odom'],
              'killed_after_sigint_timeout': slow}
    print('| node | RSS before (MiB) | RSS after (MiB) |')
    print('|---|---|---|')
    for name in nodes:
        print(f'| {name} | {before[name]:.1f} | {after[name]:.1f} |')
    print(f'\nclouds played {clouds}, grids published {counts["grids"]} '
          f'({clouds - counts["grids"]} clouds without a grid); odometry played '
          f'{result["odom_played"]}, received {counts["odom"]}; {result["seconds"]:.0f} s')
    if slow:
        print(f'not stopped within 10 s of SIGINT, killed: {", ".join(slow)}')
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
