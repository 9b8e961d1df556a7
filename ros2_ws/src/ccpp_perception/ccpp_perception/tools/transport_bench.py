"""ccpp-transport-bench: how many ZED-sized clouds cross between processes at the wrapper's rates.

    ccpp-transport-bench --seconds 10 --out out/transport-bench.json

For each resolution and QoS, a publisher process sends ZED-layout clouds (16-byte points) at
the rate the ZED wrapper publishes that resolution, for `--seconds`, while this process
subscribes with the perception node's QoS (best effort, raw bytes, no deserialisation) and
counts what arrives. Prints a table and writes JSON. Transport only: no pipeline runs, so this
is the ceiling of what perception_node can be given. Uses the Fast DDS profile of the
environment (scripts/env.sh sets ccpp_bringup's).
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import time
from typing import Optional, Sequence

from ccpp_common.report import print_table, write_json

# (name, width, height, rate Hz): the ZED 2i's resolutions and the wrapper's usual grab rates.
RESOLUTIONS = [('VGA', 672, 376, 30.0), ('HD720', 1280, 720, 30.0),
               ('HD1080', 1920, 1080, 30.0), ('HD2K', 2208, 1242, 15.0)]

PUBLISHER = r'''
import sys, time
import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2, PointField
width, height = int(sys.argv[1]), int(sys.argv[2])
rate, seconds, reliable = float(sys.argv[3]), float(sys.argv[4]), sys.argv[5] == '1'
rclpy.init()
node = rclpy.create_node('transport_bench_publisher')
qos = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE if reliable
                 else ReliabilityPolicy.BEST_EFFORT)
publisher = node.create_publisher(PointCloud2, 'transport_bench/cloud', qos)
cloud = PointCloud2(height=height, width=width, point_step=16, row_step=16 * width,
                    is_dense=False)
cloud.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                for i, n in enumerate(('x', 'y', 'z', 'rgb'))]
cloud.data = np.random.default_rng(0).random((height * width, 4), dtype=np.float32).tobytes()
cloud.header.frame_id = 'zed_left_camera_frame'
deadline = time.monotonic() + 10
while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.5)
sent, began = 0, time.monotonic()
while time.monotonic() - began < seconds:
    cloud.header.stamp.sec = sent
    publisher.publish(cloud)
    sent += 1
    next_time = began + sent / rate
    while time.monotonic() < next_time:
        rclpy.spin_once(node, timeout_sec=max(0.0, min(0.01, next_time - time.monotonic())))
print(sent, flush=True)
time.sleep(1.0)
node.destroy_node()
rclpy.try_shutdown()
'''


def measure(width: int, height: int, rate: float, seconds: float, reliable: bool) -> dict:
    """Return sent, received and the share received for one resolution and QoS."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import PointCloud2
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('transport_bench_listener', context=context)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    from rclpy.event_handler import SubscriptionEventCallbacks
    received, lost = [], []
    # The middleware's own count of the samples it lost (sequence gaps), as perception_node
    # reports it.
    events = SubscriptionEventCallbacks(message_lost=lambda s: lost.append(s.total_count_change))
    node.create_subscription(PointCloud2, 'transport_bench/cloud',
                             lambda raw: received.append(len(raw)), qos_profile_sensor_data,
                             raw=True, event_callbacks=events)
    publisher = subprocess.Popen([sys.executable, '-c', PUBLISHER, str(width), str(height),
                                  str(rate), str(seconds), '1' if reliable else '0'],
                                 stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + seconds + 20
    while publisher.poll() is None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    for _ in range(20):
        executor.spin_once(timeout_sec=0.05)
    output = publisher.communicate(timeout=10)[0].strip().splitlines()
    sent = int(output[-1]) if output else 0
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    size = width * height * 16
    whole = sum(1 for n in received if n >= size)
    return {'sent': sent, 'received': whole, 'share': whole / sent if sent else 0.0,
            'lost_reported': int(sum(lost)),
            'cloud_mb': round(size / 1e6, 1), 'rate_hz': rate, 'reliable': reliable}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-transport-bench',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--resolutions', default=','.join(r[0] for r in RESOLUTIONS),
                        help='comma-separated subset of ' + ', '.join(r[0] for r in RESOLUTIONS))
    parser.add_argument('--out', type=Path)
    args = parser.parse_args(argv)
    chosen = set(args.resolutions.split(','))
    rows = []
    for name, width, height, rate in [r for r in RESOLUTIONS if r[0] in chosen]:
        for reliable in (False, True):
            row = dict(resolution=name, **measure(width, height, rate, args.seconds, reliable))
            rows.append(row)
            print(row, flush=True)
    print_table(('resolution', 'MB', 'rate Hz', 'publisher QoS', 'sent', 'received', 'share',
                 'lost, as DDS reports it'),
                [(r['resolution'], r['cloud_mb'], f'{r["rate_hz"]:g}',
                  'reliable' if r['reliable'] else 'best effort', r['sent'], r['received'],
                  f'{100 * r["share"]:.1f} %', r['lost_reported']) for r in rows])
    write_json(args.out, {'profile': os.environ.get('FASTDDS_DEFAULT_PROFILES_FILE'),
                          'seconds': args.seconds, 'rows': rows})
    return 0


if __name__ == '__main__':
    sys.exit(main())
