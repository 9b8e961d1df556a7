"""ccpp-play: play a rosbag2 bag back as recorded, republishing the raw CDR bytes.

    ccpp-play bags/sim_run --rate 2 --loop --start-offset 3 --topics /odom \
        --remap /odom:=/robot/odom --clock

No deserialise/serialise round trip: each message is published as the bytes in the bag. Timing
follows the recorded receive times, divided by --rate. A corrupt or truncated bag, or a message
type this installation does not know, stops playback with an error naming the file or topic.

Messages are streamed from the file, one at a time, so memory stays flat whatever the bag's
size (a real ZED bag is gigabytes); each pass of --loop reads the file again.
"""

import argparse
import importlib
from pathlib import Path
import sys
import time
from typing import Dict, Iterator, List, Optional, Sequence, Tuple

import rclpy
from rclpy.qos import QoSProfile
from tqdm import tqdm

from ccpp_sim.bag_qos import qos_from_bag


class BagError(RuntimeError):
    """A bag that cannot be played; the message names the file or topic."""


def message_class(topic: str, msgtype: str):
    """Return the rclpy class of a bag's message type, or raise BagError naming the topic."""
    try:
        package, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, ImportError, AttributeError) as error:
        raise BagError(f'topic {topic}: unknown message type {msgtype!r} ({error})') from error


class BagStream:
    """A bag's chosen connections and a way to stream its messages; checked on opening."""

    def __init__(self, path: Path, topics: Optional[Sequence[str]] = None) -> None:
        from rosbags.rosbag2 import Reader
        self.path = Path(path)
        try:
            with Reader(self.path) as reader:
                self.connections = [c for c in reader.connections
                                    if not topics or c.topic in topics]
                if topics:
                    unknown = set(topics) - {c.topic for c in reader.connections}
                    if unknown:
                        raise BagError(f'{path}: no topic {sorted(unknown)} in the bag')
                self.start_ns = reader.start_time
                self.count = sum(c.msgcount for c in self.connections)
        except BagError:
            raise
        except Exception as error:  # rosbags raises its own errors for broken files
            raise BagError(f'{path}: cannot read the bag ({type(error).__name__}: '
                           f'{error})') from error

    def messages(self, start_offset: float = 0.0) -> Iterator[Tuple[int, str, bytes]]:
        """Yield (timestamp_ns, topic, raw CDR) in time order, from `start_offset` s on."""
        from rosbags.rosbag2 import Reader
        start = self.start_ns + int(start_offset * 1e9)
        try:
            with Reader(self.path) as reader:
                chosen = {c.id for c in self.connections}
                wanted = [c for c in reader.connections if c.id in chosen]
                for connection, stamp, raw in reader.messages(wanted, start=start):
                    yield stamp, connection.topic, bytes(raw)
        except Exception as error:
            raise BagError(f'{self.path}: cannot read the bag ({type(error).__name__}: '
                           f'{error})') from error


def read_bag(path: Path, topics: Optional[Sequence[str]] = None):
    """Return (connections, messages as (timestamp_ns, topic, raw)) of a small bag, in memory."""
    stream = BagStream(path, topics)
    return stream.connections, list(stream.messages())


def play(path: Path, rate: float = 1.0, loop: bool = False, start_offset: float = 0.0,
         topics: Optional[Sequence[str]] = None, remap: Optional[Dict[str, str]] = None,
         clock: bool = False, progress: bool = True, node=None, loops: int = 0,
         wait_for_subscribers: float = 0.0) -> Dict[str, int]:
    """Play a bag; return the messages published per topic. `loops` > 0 bounds --loop.

    With `wait_for_subscribers` > 0, playback starts once every topic has a subscriber (or after
    that many seconds), so that a late subscriber misses nothing of a reliable topic.
    """
    if rate <= 0:
        raise BagError('rate must be > 0')
    bag = BagStream(path, topics)
    if bag.count == 0:
        raise BagError(f'{path}: no messages to play')
    connections = bag.connections
    remap = remap or {}
    own = node is None
    if own:
        rclpy.init()
        node = rclpy.create_node('ccpp_play')
    published: Dict[str, int] = {}
    try:
        publishers = {}
        for connection in connections:
            cls = message_class(connection.topic, connection.msgtype)
            qos = qos_from_bag(getattr(connection.ext, 'offered_qos_profiles', ()))
            name = remap.get(connection.topic, connection.topic)
            publishers[connection.topic] = node.create_publisher(cls, name, qos)
            published[connection.topic] = 0
        clock_publisher = None
        if clock:
            from rosgraph_msgs.msg import Clock
            clock_publisher = node.create_publisher(Clock, '/clock', QoSProfile(depth=10))
        deadline = time.monotonic() + wait_for_subscribers
        while time.monotonic() < deadline and not all(
                p.get_subscription_count() > 0 for p in publishers.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
        pass_count = 0
        while True:
            pass_count += 1
            began = time.monotonic()
            start: Optional[int] = None
            bar = tqdm(total=bag.count if not start_offset else None, unit='msg',
                       desc=str(path), disable=not progress)
            for stamp, topic, raw in bag.messages(start_offset):
                if start is None:
                    start = stamp
                due = began + (stamp - start) * 1e-9 / rate
                while True:
                    wait = due - time.monotonic()
                    if wait <= 0:
                        break
                    rclpy.spin_once(node, timeout_sec=min(wait, 0.05))
                if clock_publisher is not None:
                    from rosgraph_msgs.msg import Clock
                    message = Clock()
                    message.clock.sec, message.clock.nanosec = divmod(stamp, 10 ** 9)
                    clock_publisher.publish(message)
                publishers[topic].publish(raw)
                published[topic] += 1
                bar.update()
            bar.close()
            if start is None:
                raise BagError(f'{path}: no messages after --start-offset {start_offset} s')
            if not loop or (loops and pass_count >= loops):
                break
        # Let reliable messages drain before the publishers go.
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        if own:
            node.destroy_node()
            rclpy.try_shutdown()
    return published


def parse_remaps(pairs: List[str]) -> Dict[str, str]:
    remap = {}
    for pair in pairs:
        if ':=' not in pair:
            raise BagError(f'--remap {pair!r}: expected FROM:=TO')
        source, target = pair.split(':=', 1)
        remap[source] = target
    return remap


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-play', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path)
    parser.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    parser.add_argument('--loop', action='store_true', help='play again and again')
    parser.add_argument('--loops', type=int, default=0, help='with --loop: stop after N passes')
    parser.add_argument('--start-offset', type=float, default=0.0, help='skip the first seconds')
    parser.add_argument('--topics', nargs='+', help='play only these topics')
    parser.add_argument('--remap', nargs='+', default=[], help='FROM:=TO topic remappings')
    parser.add_argument('--clock', action='store_true', help='publish /clock from bag time')
    parser.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='SECONDS',
                        help='start once every topic has a subscriber (at most SECONDS)')
    parser.add_argument('--no-progress', action='store_true')
    args = parser.parse_args(argv)
    try:
        counts = play(args.bag, args.rate, args.loop, args.start_offset, args.topics,
                      parse_remaps(args.remap), args.clock, not args.no_progress,
                      loops=args.loops, wait_for_subscribers=args.wait_for_subscribers)
    except BagError as error:
        print(f'ccpp-play: {error}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    for topic, count in counts.items():
        print(f'{topic}: {count} messages published')
    return 0


if __name__ == '__main__':
    sys.exit(main())
