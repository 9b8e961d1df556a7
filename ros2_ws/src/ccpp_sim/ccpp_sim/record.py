"""ccpp-record: record chosen topics, raw, into a rosbag2 MCAP bag.

    ccpp-record /odom /zed/zed_node/point_cloud/cloud_registered cmd_vel --out bags/run \
        --duration 20

Messages are written as the CDR bytes they arrived in; metadata.yaml lists each topic's offered
QoS profiles, as rosbag2 does, so that playback can offer the same.
"""

import argparse
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ccpp_sim.bag_qos import qos_to_bag
from ccpp_sim.play import message_class


def record(topics: Sequence[str], out: Path, duration: float, discovery_timeout: float = 10.0,
           node=None) -> dict:
    """Record `topics` for `duration` seconds into `out`; return messages per topic."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    typestore = get_typestore(Stores.ROS2_JAZZY)
    own = node is None
    if own:
        from rclpy.signals import SignalHandlerOptions
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # SIGINT closes the bag
        node = rclpy.create_node('ccpp_record')
    counts = {}
    try:
        wanted = {t if t.startswith('/') else '/' + t for t in topics}
        deadline = time.monotonic() + discovery_timeout
        found = {}
        while time.monotonic() < deadline and len(found) < len(wanted):
            for name, types in node.get_topic_names_and_types():
                if (name in wanted and name not in found
                        and node.get_publishers_info_by_topic(name)):
                    found[name] = types[0]
            rclpy.spin_once(node, timeout_sec=0.1)
        missing = wanted - set(found)
        if missing:
            raise RuntimeError(f'no publisher found for {sorted(missing)}')
        for msgtype in found.values():
            register_type(typestore, msgtype)
        writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        try:
            for name, msgtype in found.items():
                offered = [info.qos_profile for info in node.get_publishers_info_by_topic(name)]
                connection = writer.add_connection(name, msgtype, typestore=typestore,
                                                   offered_qos_profiles=qos_to_bag(offered))
                reliable = any(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
                qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE if reliable
                                 else ReliabilityPolicy.BEST_EFFORT)
                counts[name] = 0

                def store(raw, connection=connection, name=name):
                    writer.write(connection, node.get_clock().now().nanoseconds, raw)
                    counts[name] += 1

                node.create_subscription(message_class(name, msgtype), name, store, qos,
                                         raw=True)
            end = time.monotonic() + duration
            try:
                while time.monotonic() < end:
                    rclpy.spin_once(node, timeout_sec=0.05)
            except KeyboardInterrupt:
                pass  # SIGINT ends the recording; the bag is closed properly below
        finally:
            writer.close()
    finally:
        if own:
            node.destroy_node()
            rclpy.try_shutdown()
    return counts


def register_type(typestore, msgtype: str) -> None:
    """Teach rosbags a type it does not ship (ccpp_msgs) from the installed .msg file."""
    if msgtype in typestore.types:
        return
    from ament_index_python.packages import get_package_share_directory
    from rosbags.typesys import get_types_from_msg
    package, kind, name = msgtype.split('/')
    definition = Path(get_package_share_directory(package)) / kind / f'{name}.msg'
    typestore.register(get_types_from_msg(definition.read_text(), msgtype))


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-record', description=__doc__.split('\n')[0])
    parser.add_argument('topics', nargs='+')
    parser.add_argument('--out', type=Path, required=True, help='bag folder (must not exist)')
    parser.add_argument('--duration', type=float, default=1e9,
                        help='seconds to record (default: until SIGINT)')
    args = parser.parse_args(argv)
    try:
        counts = record(args.topics, args.out, args.duration)
    except (RuntimeError, OSError) as error:
        print(f'ccpp-record: {error}', file=sys.stderr)
        return 1
    for topic, count in counts.items():
        print(f'{topic}: {count} messages')
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
