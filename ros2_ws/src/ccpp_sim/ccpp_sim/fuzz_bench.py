"""ccpp-fuzz-bench: the planner's control loop while invalid messages rain on its inputs.

    ccpp-fuzz-bench --seconds 30 --out out/fuzz-bench.json

Runs the closed loop (sim_node, perception_node, planner_node as processes) on the bundled garden
and, from this process, publishes on /odom and perception/occupancy_grid a fuzz set: grids with
a wrong data length, zero, negative or NaN resolution, no cells, a wrong frame, a stamp a day off,
a 5000 x 5000 grid; odometry with NaN or infinite positions, zero or non-unit quaternions, a
wrong frame, a stamp a day off. It measures the gaps between the planner's cmd_vel messages (one
a control period while it covers) and reports the worst, with the planner's drop counts from
/diagnostics. Prints a table and writes JSON.
"""

import argparse
import array
import json
import os
from pathlib import Path
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_sim.closed_loop import load_config, start_nodes, stop_nodes
from ccpp_sim.demo import share


def fuzz_messages(stamp, day_off, huge: bool = True) -> Dict[str, List]:
    """Return the invalid grids and odometry messages of the fuzz set."""
    from nav_msgs.msg import OccupancyGrid, Odometry

    def grid(width=80, height=80, resolution=0.1, frame='base_link', when=stamp, cells=None):
        message = OccupancyGrid()
        message.header.stamp, message.header.frame_id = when, frame
        message.info.width, message.info.height = width, height
        message.info.resolution = resolution
        message.info.origin.position.x = message.info.origin.position.y = -4.0
        message.info.origin.orientation.w = 1.0
        count = width * height if cells is None else cells
        message.data = array.array('b', bytes(count))
        return message

    def odometry(x=0.25, y=0.25, q=(0.0, 0.0, 0.0, 1.0), frame='odom', when=stamp):
        message = Odometry()
        message.header.stamp, message.header.frame_id = when, frame
        message.pose.pose.position.x, message.pose.pose.position.y = x, y
        o = message.pose.pose.orientation
        o.x, o.y, o.z, o.w = q
        return message

    nan, inf = float('nan'), float('inf')
    return {
        'grids': [grid(cells=80 * 80 - 1), grid(resolution=0.0), grid(resolution=-0.1),
                  grid(resolution=nan), grid(width=0), grid(frame='map'), grid(when=day_off)]
        + ([grid(width=5000, height=5000)] if huge else []),
        'odometry': [odometry(x=nan), odometry(y=inf), odometry(q=(0.0, 0.0, 0.0, 0.0)),
                     odometry(q=(0.0, 0.0, 0.0, 3.0)), odometry(q=(nan, 0.0, 0.0, 1.0)),
                     odometry(frame='map'), odometry(when=day_off)],
    }


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-fuzz-bench', description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=30.0)
    parser.add_argument('--rate', type=float, default=5.0,
                        help='fuzz sets a second (0: none, the baseline)')
    parser.add_argument('--no-huge', action='store_true', help='leave out the 5000 x 5000 grid')
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 44)))
    parser.add_argument('--out', type=Path)
    args = parser.parse_args(argv)
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import OccupancyGrid, Odometry
    config = load_config(share('ccpp_sim') / 'config' / 'closed_loop.yaml')
    config['sim_node']['world'] = str(share('ccpp_sim') / 'worlds' / config['sim_node']['world'])
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    logs = (args.out.parent if args.out else Path('out')) / 'fuzz-bench-logs'
    nodes = start_nodes(config, logs, env)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=args.domain)
    node = rclpy.create_node('ccpp_fuzzer', context=context)
    arrivals: List[float] = []
    dropped: Dict[str, int] = {}
    node.create_subscription(Twist, 'cmd_vel', lambda _: arrivals.append(time.monotonic()), 100)

    def on_diagnostics(message) -> None:
        for status in message.status:
            for value in status.values:
                if value.key.startswith('dropped: '):
                    dropped[value.key[len('dropped: '):]] = int(value.value)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    grids = node.create_publisher(OccupancyGrid, 'perception/occupancy_grid', 10)
    odometry = node.create_publisher(Odometry, '/odom', 10)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        warm_up = time.monotonic() + 60.0
        while len(arrivals) < 20 and time.monotonic() < warm_up:  # the planner is covering
            executor.spin_once(timeout_sec=0.05)
        began, next_burst, sent = time.monotonic(), 0.0, 0
        arrivals.clear()
        while time.monotonic() - began < args.seconds:
            if args.rate > 0 and time.monotonic() >= next_burst:
                now = node.get_clock().now()
                day_off = now.to_msg()
                day_off.sec -= 86400
                fuzz = fuzz_messages(now.to_msg(), day_off, huge=not args.no_huge)
                for message in fuzz['grids']:
                    grids.publish(message)
                for message in fuzz['odometry']:
                    odometry.publish(message)
                sent += len(fuzz['grids']) + len(fuzz['odometry'])
                next_burst = time.monotonic() + 1.0 / args.rate
            executor.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        codes = stop_nodes(nodes)
        node.destroy_node()
        rclpy.shutdown(context=context)
    gaps = np.diff(np.array(arrivals)) * 1000.0
    control_period_ms = 1000.0 / float(config['planner_node'].get('control_rate', 20.0))
    result = {'seconds': args.seconds, 'rate': args.rate, 'huge_grid': not args.no_huge,
              'fuzz_messages_sent': sent,
              'cmd_vel_messages': len(arrivals), 'control_period_ms': control_period_ms,
              'worst_gap_ms': float(gaps.max()) if len(gaps) else None,
              'p99_gap_ms': float(np.percentile(gaps, 99)) if len(gaps) else None,
              'median_gap_ms': float(np.median(gaps)) if len(gaps) else None,
              'dropped_by_the_planner': dropped, 'exit_codes': codes}
    print('| fuzz messages | cmd_vel messages | median gap ms | p99 gap ms | worst gap ms |')
    print('|---|---|---|---|---|')
    print(f'| {sent} | {len(arrivals)} | {result["median_gap_ms"]:.1f} | '
          f'{result["p99_gap_ms"]:.1f} | {result["worst_gap_ms"]:.1f} |')
    print(f'dropped by the planner: {dropped}; exit codes {codes}')
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
    return 0 if codes.get('planner_node') == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
