"""ccpp-playback-soak: make a bag of over 1 GB with the simulator, play it, watch ccpp-play's RSS.

    ccpp-playback-soak --bag out/big_bag --size-gb 1.1 --rate 10 --out out/playback_soak.json

The bag holds the simulator's own HD720 clouds (sim_node's camera and world, the robot driving a
circle on the small garden) and odometry at their rates, written straight to MCAP (no DDS).
Then `ccpp-play` plays it in a process of its own while its resident memory is sampled every
0.2 s; the table gives the RSS at the start of playback, its peak and at the end, and the JSON
every sample.
"""

import argparse
import json
import math
from pathlib import Path
import shutil
import subprocess
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ccpp_sim.soak import rss_mb

WORLD = Path(__file__).resolve().parent.parent / 'worlds' / 'small_garden.txt'


def make_bag(out: Path, size_gb: float, width: int = 1280, height: int = 720,
             cloud_rate: float = 15.0) -> dict:
    """Write a sim bag of `size_gb` GB or more: the clouds and odometry of a robot on a circle."""
    from builtin_interfaces.msg import Time
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    from ccpp_perception.messages import zed_cloud
    from ccpp_perception.pipeline import CameraMount
    from ccpp_perception.tools.synthetic import render_cloud, ZedCamera
    from ccpp_sim.world import SimWorld
    world = SimWorld.from_file(WORLD, 0.5)
    fx = (width / 2) / math.tan(math.radians(110) / 2)
    camera = ZedCamera(width, height, fx, fx, 8.0, CameraMount(0.2, 0.0, 0.5, 0.0, 0.3))
    boxes = world.boxes()
    rng = np.random.default_rng(0)
    if out.exists():
        shutil.rmtree(out)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    written, clouds, began = 0, 0, time.time()
    try:
        cloud_topic = writer.add_connection('/zed/zed_node/point_cloud/cloud_registered',
                                            'sensor_msgs/msg/PointCloud2', typestore=typestore)
        odom_topic = writer.add_connection('/odom', 'nav_msgs/msg/Odometry', typestore=typestore)
        frame = None
        while written < size_gb * 1e9:
            t = clouds / cloud_rate
            x, y, yaw = 2.0 + 0.8 * math.cos(0.2 * t), 2.0 + 0.8 * math.sin(0.2 * t), 0.2 * t + 1.6
            stamp = Time(sec=int(t), nanosec=int((t % 1) * 1e9))
            if frame is None or clouds % 10 == 0:  # rendering is the slow part: reuse a frame
                frame = render_cloud(camera, boxes, rng, 0.1, 0.001, 0.01, (x, y, yaw))
            raw = serialize_message(zed_cloud(frame, stamp))
            ns = int(t * 1e9)
            writer.write(cloud_topic, ns, raw)
            for k in range(3):  # odometry at 3 x the cloud rate
                odometry = Odometry()
                odometry.header.frame_id, odometry.child_frame_id = 'odom', 'base_link'
                odometry.header.stamp = stamp
                odometry.pose.pose.position.x, odometry.pose.pose.position.y = x, y
                odometry.pose.pose.orientation.z = math.sin(yaw / 2)
                odometry.pose.pose.orientation.w = math.cos(yaw / 2)
                writer.write(odom_topic, ns + k * int(1e9 / cloud_rate / 3),
                             serialize_message(odometry))
            written += len(raw)
            clouds += 1
    finally:
        writer.close()
    size = sum(f.stat().st_size for f in out.rglob('*') if f.is_file())
    return {'clouds': clouds, 'bytes_on_disk': size, 'cloud_bytes': len(raw),
            'seconds': round(time.time() - began, 1)}


def play_and_watch(bag: Path, rate: float, executable: str) -> dict:
    """Play `bag` with ccpp-play in its own process; sample its RSS every 0.2 s."""
    process = subprocess.Popen([executable, str(bag), '--rate', str(rate), '--no-progress'],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    samples = []
    began = time.monotonic()
    while process.poll() is None:
        try:
            samples.append((round(time.monotonic() - began, 2), round(rss_mb(process.pid), 1)))
        except (FileNotFoundError, ProcessLookupError):
            break
        time.sleep(0.2)
    output = process.communicate()[0].decode(errors='replace')
    if process.returncode != 0:
        raise RuntimeError(f'ccpp-play failed ({process.returncode}): {output[-2000:]}')
    samples = [(t, r) for t, r in samples if r == r and r > 0]  # not before exec, not after exit
    rss = [r for _, r in samples]
    # The first second is the interpreter and rclpy starting, the last the drain and shutdown:
    # "start" and "end" are the first and last samples of the playback between them.
    last = samples[-1][0] if samples else 0.0
    settled = [r for t, r in samples if 1.0 <= t <= last - 1.0] or rss[-1:]
    return {'seconds': round(time.monotonic() - began, 1), 'rss_start_mb': settled[0],
            'rss_peak_mb': max(rss), 'rss_end_mb': settled[-1], 'samples': samples,
            'played': output.strip().splitlines()[-2:]}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='ccpp-playback-soak',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--bag', type=Path, default=Path('out/big_bag'))
    parser.add_argument('--size-gb', type=float, default=1.1)
    parser.add_argument('--rate', type=float, default=10.0, help='playback rate (default 10)')
    parser.add_argument('--keep', action='store_true', help='use the bag if it is there')
    parser.add_argument('--out', type=Path)
    args = parser.parse_args(argv)
    from ccpp_sim.closed_loop import executable
    made = None
    if not (args.keep and args.bag.exists()):
        made = make_bag(args.bag, args.size_gb)
        print(f'bag: {made["clouds"]} clouds, {made["bytes_on_disk"] / 1e9:.2f} GB on disk, '
              f'{made["seconds"]} s to write')
    watched = play_and_watch(args.bag, args.rate, executable('ccpp-play'))
    size = sum(f.stat().st_size for f in args.bag.rglob('*') if f.is_file())
    print('| bag GB | playback s | RSS start MiB | RSS peak MiB | RSS end MiB |')
    print('|---|---|---|---|---|')
    print(f'| {size / 1e9:.2f} | {watched["seconds"]} | {watched["rss_start_mb"]} | '
          f'{watched["rss_peak_mb"]} | {watched["rss_end_mb"]} |')
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({'command': 'ccpp-playback-soak ' + ' '.join(
            sys.argv[1:] if argv is None else argv), 'bag_bytes': size, 'made': made,
            **watched}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
