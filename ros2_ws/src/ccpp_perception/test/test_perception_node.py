"""perception_node over real DDS: the real stereo bag, QoS compatibility, malformed clouds."""

from pathlib import Path

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from hypothesis import given, HealthCheck, settings, strategies as st
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import PointCloud2, PointField

from ccpp_perception.cloud_fields import xyz_view
from ccpp_perception.messages import grid_array, zed_cloud
from ccpp_perception.perception_node import PerceptionNode
from ccpp_perception.pipeline import GROUND, OBSTACLE, ObstacleGridPipeline
from ccpp_perception.tools.bench import TABLE_CONFIG
from ccpp_perception.tools.pcd_to_bag import optical_to_rep103, ZED_TOPIC

ROOT = Path(__file__).resolve().parents[4]
BAG = ROOT / 'bags' / 'table_mug'
PCD = ROOT.parent / 'shared' / 'data' / 'pointclouds' / 'table_scene_mug_stereo_textured.pcd'


def table_parameters():
    mount = TABLE_CONFIG['mount']
    values = {f'camera_{a}': float(getattr(mount, a))
              for a in ('x', 'y', 'z', 'roll', 'pitch', 'yaw')}
    values.update({k: v for k, v in TABLE_CONFIG.items() if k != 'mount'})
    return [Parameter(name, value=value) for name, value in values.items()]


def start(ros, parameters=()):
    node = ros.add(PerceptionNode(context=ros.context, parameter_overrides=list(parameters)))
    grids = []
    listener = ros.node('grid_listener')
    listener.create_subscription(OccupancyGrid, 'perception/occupancy_grid', grids.append,
                                 QoSProfile(depth=10))
    return node, listener, grids


def mug_centre_in_base_link(raw_cloud):
    """Find the mug independently of the pipeline: open3d plane fit, points above, DBSCAN.

    On the bag's own cloud (the real stereo points, already in the REP-103 camera frame).
    """
    import open3d as o3d
    from ccpp_perception.cloud_cdr import read_point_cloud
    cloud = read_point_cloud(raw_cloud)
    points = xyz_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                      cloud.is_bigendian, cloud.data).reshape(-1, 3).astype(np.float64)
    points = points[np.isfinite(points).all(axis=1)]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    plane, _ = cloud.segment_plane(0.01, 3, 500)
    plane = np.asarray(plane) * np.sign(plane[2])
    height = points @ plane[:3] + plane[3]
    above = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
        points[(height > 0.03) & (height < 0.3)]))
    labels = np.asarray(above.cluster_dbscan(eps=0.02, min_points=20))
    mug = np.asarray(above.points)[labels == np.bincount(labels[labels >= 0]).argmax()]
    mount = TABLE_CONFIG['mount']
    return (mug @ mount.rotation().T + mount.translation()).mean(axis=0)


def test_real_stereo_bag_gives_table_ground_and_the_mug_as_the_only_obstacle(ros):
    from rosbags.rosbag2 import Reader
    node, listener, grids = start(ros, table_parameters())
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
    with Reader(BAG) as reader:
        raw_clouds = [raw for _, _, raw in reader.messages()]
    assert len(raw_clouds) >= 1

    def heard():
        publisher.publish(raw_clouds[0])
        return bool(grids)

    assert ros.spin_until(heard, timeout=20.0)
    grid_message = grids[0]
    assert grid_message.header.frame_id == 'base_link'
    assert (grid_message.header.stamp.sec, grid_message.header.stamp.nanosec) == (1700000000, 0)
    grid = grid_array(grid_message)
    resolution = grid_message.info.resolution
    origin = grid_message.info.origin.position
    mug = mug_centre_in_base_link(raw_clouds[0])
    row, col = int((mug[1] - origin.y) / resolution), int((mug[0] - origin.x) / resolution)
    assert (grid[row - 1:row + 2, col - 1:col + 2] == OBSTACLE).any(), 'mug not where it stands'
    rows, cols = np.nonzero(grid == OBSTACLE)
    centres = np.column_stack([origin.x + (cols + 0.5) * resolution,
                               origin.y + (rows + 0.5) * resolution])
    distance = np.linalg.norm(centres - mug[:2], axis=1)
    assert distance.max() <= 0.05 + 1.5 * resolution, 'an obstacle cell away from the mug'
    assert (grid == GROUND).sum() > 50
    assert grid[row, col + 4] == GROUND or grid[row, col - 4] == GROUND  # table top around it


@pytest.mark.skipif(not PCD.is_file(), reason='shared data not beside the checkout')
def test_the_bag_holds_the_real_stereo_points_in_the_rep103_camera_frame():
    import open3d as o3d
    from rosbags.rosbag2 import Reader
    from ccpp_perception.cloud_cdr import read_point_cloud
    with Reader(BAG) as reader:
        raw = next(raw for _, _, raw in reader.messages())
    cloud = read_point_cloud(raw)
    ours = xyz_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                    cloud.is_bigendian, cloud.data).reshape(-1, 3).astype(np.float64)
    ours = ours[np.isfinite(ours).all(axis=1)]
    source = np.asarray(o3d.io.read_point_cloud(str(PCD)).points)
    source = optical_to_rep103(source[np.isfinite(source).all(axis=1)])
    assert len(ours) == len(source)
    np.testing.assert_allclose(ours[np.lexsort(ours.T)], source[np.lexsort(source.T)], atol=1e-6)


def small_cloud(frame_id='zed_left_camera_frame'):
    xs, ys = np.meshgrid(np.linspace(1, 3, 40), np.linspace(-1, 1, 40))
    points = np.zeros((40, 40, 4), dtype=np.float32)
    points[..., 0], points[..., 1], points[..., 2] = xs, ys, -0.45
    return zed_cloud(points, Time(sec=5, nanosec=7), frame_id)


def test_reliable_and_best_effort_publishers_are_both_accepted(ros):
    node, listener, grids = start(ros, [Parameter('camera_pitch', value=0.0),
                                        Parameter('camera_x', value=0.0)])
    for reliability in (ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT):
        publisher = listener.create_publisher(
            PointCloud2, ZED_TOPIC, QoSProfile(depth=5, reliability=reliability))
        before = len(grids)

        def heard():
            publisher.publish(small_cloud())
            return len(grids) > before

        assert ros.spin_until(heard, timeout=10.0), reliability
        listener.destroy_publisher(publisher)
    assert (grids[-1].header.stamp.sec, grids[-1].header.stamp.nanosec) == (5, 7)
    assert (grid_array(grids[-1]) == GROUND).sum() > 100


malformed_fields = st.lists(st.builds(
    PointField, name=st.sampled_from(['x', 'y', 'z', 'rgb', 'intensity']),
    offset=st.integers(0, 40), datatype=st.integers(1, 8), count=st.just(1)), max_size=5)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fields=malformed_fields, point_step=st.integers(0, 40), width=st.integers(0, 30),
       height=st.integers(0, 3), big_endian=st.booleans(), data=st.binary(max_size=600))
def test_malformed_clouds_never_crash_the_node_nor_publish_a_grid(
        fields, point_step, width, height, big_endian, data):
    from conftest import RosHarness
    ros = RosHarness()
    try:
        node, listener, grids = start(ros)
        publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
        cloud = PointCloud2(height=height, width=width, point_step=point_step,
                            row_step=point_step * width, is_bigendian=big_endian,
                            fields=fields, data=data)
        raw = serialize_message(cloud)
        assert ros.spin_until(lambda: publisher.publish(raw) or node.clouds_received > 0, 10.0)
        names = {f.name for f in fields if f.datatype == PointField.FLOAT32}
        if node.clouds_rejected:
            # Every drop is counted under a named reason, and its detail says why.
            assert sum(node.rejections.values()) == node.clouds_rejected
            assert all(kind for kind in node.rejections) and node.last_rejection
            # A usable cloud (stamp 5.000000007) follows on the same publisher: the node handles
            # clouds in order, so a grid of the rejected one would arrive before its grid.
            good = small_cloud()
            assert ros.spin_until(lambda: publisher.publish(good) or bool(grids), 10.0)
            stamps = {(g.header.stamp.sec, g.header.stamp.nanosec) for g in grids}
            assert stamps == {(5, 7)}, 'a rejected cloud produced a grid'
        else:
            # Accepted only when usable: float32 x, y, z that fit and enough data.
            assert {'x', 'y', 'z'} <= names and not big_endian and width * height > 0
            assert len(data) >= width * height * point_step
            assert ros.spin_until(lambda: bool(grids), 5.0)
            points = xyz_view(fields, point_step, width, height, big_endian, data)
            if height == 1:
                points = points[0]
            expected = ObstacleGridPipeline(node.pipeline.config).process(points).grid
            assert (grid_array(grids[0]) == expected).all(), "the grid is not the pipeline's"
    finally:
        ros.close()


def test_a_cloud_with_padded_rows_gives_the_grid_of_the_same_cloud_without_padding(ros):
    node, listener, grids = start(ros, [Parameter('camera_pitch', value=0.0),
                                        Parameter('camera_x', value=0.0)])
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
    plain = small_cloud()
    padded = small_cloud()
    row = plain.width * plain.point_step
    rows = np.frombuffer(bytes(plain.data), dtype=np.uint8).reshape(plain.height, row)
    # Four points' worth of bytes after each row that, read as points, are a wall 2 m ahead,
    # 0.16-0.25 m above the ground, dense enough that no outlier filter takes it away.
    fake = np.zeros((plain.height, 4, 4), dtype=np.float32)
    fake[..., 0] = 2.0
    fake[..., 1] = np.linspace(-1.0, 1.0, plain.height)[:, None]
    fake[..., 2] = -0.2 + 0.03 * np.arange(4)[None, :]
    garbage = fake.view(np.uint8).reshape(plain.height, 64)
    padded.row_step = row + 64
    padded.data = np.concatenate([rows, garbage], axis=1).tobytes()
    padded.header.stamp.sec = 6  # its grid is told apart by the stamp
    for cloud in (plain, padded):
        sec = cloud.header.stamp.sec
        assert ros.spin_until(lambda: publisher.publish(cloud) or any(
            g.header.stamp.sec == sec for g in grids), 10.0)
    assert node.clouds_rejected == 0
    assert grids[-1].header.stamp.sec == 6 and grids[0].header.stamp.sec == 5
    assert (grid_array(grids[-1]) == grid_array(grids[0])).all()
    assert (grid_array(grids[0]) == GROUND).sum() > 100
    assert not (grid_array(grids[-1]) == OBSTACLE).any(), 'the padding was read as points'


def test_a_burst_of_bad_clouds_is_counted_per_reason_in_diagnostics(ros):
    node, listener, grids = start(ros)
    diagnostics = []
    listener.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
    empty = small_cloud()
    empty.width = empty.height = 0
    short = small_cloud()
    short.data = bytes(short.data)[:100]
    good = small_cloud()
    assert ros.spin_until(lambda: publisher.publish(good) or bool(grids), 10.0)  # matched
    for count, cloud in enumerate([empty, short] * 3, start=1):  # six in a second or so
        publisher.publish(cloud)
        assert ros.spin_until(lambda: node.clouds_rejected >= count, 5.0)
    assert node.rejections == {'empty': 3, 'data too short': 3}
    assert not node.rejected_since_log or sum(node.rejected_since_log.values()) == 5, (
        'one log line for the burst; the next says how many came since')

    def counted():
        values = {v.key: v.value for a in diagnostics for s in a.status for v in s.values}
        return values.get('dropped: empty') == '3' and values.get(
            'dropped: data too short') == '3' and values.get('grids_published') == str(
                node.grids_published)
    assert ros.spin_until(counted, 5.0), diagnostics[-1:] or 'no diagnostics'


def test_the_lifecycle_services_drive_perception_and_inactive_means_no_processing(ros):
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    node, listener, grids = start(ros, [Parameter('activate_on_start', value=False),
                                        Parameter('camera_pitch', value=0.0),
                                        Parameter('camera_x', value=0.0)])
    change = listener.create_client(ChangeState, '/perception_node/change_state')
    get = listener.create_client(GetState, '/perception_node/get_state')
    assert change.wait_for_service(timeout_sec=5.0)
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, QoSProfile(depth=5))

    def transition(kind):
        future = change.call_async(ChangeState.Request(transition=Transition(id=kind)))
        assert ros.spin_until(future.done, 5.0) and future.result().success

    def state():
        future = get.call_async(GetState.Request())
        assert ros.spin_until(future.done, 5.0)
        return future.result().current_state.id

    def published_for(seconds):
        before = len(grids)
        for _ in range(int(seconds / 0.1)):
            publisher.publish(small_cloud())
            ros.spin_for(0.1)
        return len(grids) - before

    assert state() == State.PRIMARY_STATE_UNCONFIGURED and node.pipeline is None
    transition(Transition.TRANSITION_CONFIGURE)
    assert state() == State.PRIMARY_STATE_INACTIVE
    assert published_for(1.0) == 0 and node.clouds_received == 0  # inactive: nothing processed
    transition(Transition.TRANSITION_ACTIVATE)
    assert published_for(1.0) > 0
    transition(Transition.TRANSITION_DEACTIVATE)
    ros.spin_for(0.3)
    received = node.clouds_received
    assert published_for(1.0) == 0 and node.clouds_received == received
    transition(Transition.TRANSITION_CLEANUP)
    assert state() == State.PRIMARY_STATE_UNCONFIGURED and node.pipeline is None


def test_a_wrong_mounting_is_reported_with_the_mounting_the_ground_implies(ros):
    from ccpp_perception.pipeline import CameraMount
    from ccpp_perception.tools.synthetic import render_cloud, ZedCamera
    node, listener, grids = start(ros, [Parameter('mount_check_frames', value=4)])
    diagnostics = []
    listener.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
    camera = ZedCamera(320, 180, 175.0, 175.0, 8.0, CameraMount(0.25, 0.0, 0.62, 0.0, 0.48))
    cloud = zed_cloud(render_cloud(camera, (), np.random.default_rng(3), 0.05, 0.0, 0.005),
                      Time(sec=5, nanosec=7))

    def warnings():
        return [s for a in diagnostics for s in a.status if s.level == DiagnosticStatus.WARN
                and s.name == 'ccpp_perception: camera mounting']

    def warned():
        publisher.publish(cloud)
        return bool(warnings())
    assert ros.spin_until(warned, 15.0), diagnostics[-1:] or 'no diagnostics'
    status = warnings()[0]
    assert 'camera_z=0.6' in status.message and 'camera_pitch=0.4' in status.message
    assert abs(node.mount_check.estimate.z - 0.62) < 0.03
    assert abs(node.mount_check.estimate.pitch - 0.48) < 0.02


def test_an_hd2k_cloud_from_a_publisher_in_the_same_process_gives_a_grid(ros):
    # How ZED users run it: the wrapper and the node in one process (a component container).
    node, listener, grids = start(ros, [Parameter('camera_pitch', value=0.0),
                                        Parameter('camera_x', value=0.0)])
    xs, ys = np.meshgrid(np.linspace(1, 3, 2208), np.linspace(-1, 1, 1242))
    points = np.zeros((1242, 2208, 4), dtype=np.float32)
    points[..., 0], points[..., 1], points[..., 2] = xs, ys, -0.45
    cloud = zed_cloud(points, Time(sec=5, nanosec=7))
    assert len(cloud.data) == 2208 * 1242 * 16
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
    assert ros.spin_until(lambda: publisher.publish(cloud) or bool(grids), 20.0)
    assert node.clouds_rejected == 0 and (grid_array(grids[-1]) == GROUND).sum() > 100


def photo_ground_cloud():
    """Return a level ground 1-3 m ahead: its near half real grass, its far half real cobbles.

    The colours are pixels of real photographs (test/data/real_scenes): a lawn and a street.
    """
    import cv2
    from ccpp_perception.cloud_fields import pack_bgr
    data = Path(__file__).parent / 'data' / 'real_scenes'
    grass = cv2.imread(str(data / 'building.jpg'))[555:600, 0:740]
    cobbles = cv2.imread(str(data / 'leuvenA.jpg'))[430:563, 0:540]
    xs, ys = np.meshgrid(np.linspace(1, 3, 80), np.linspace(-1, 1, 80))
    points = np.zeros((80, 80, 4), dtype=np.float32)
    points[..., 0], points[..., 1], points[..., 2] = xs, ys, -0.45
    grass = grass[np.arange(80) % len(grass), :80]  # 45 rows of grass, repeated
    bgr = np.where((xs < 2.0)[..., None], grass, cobbles[:80, :80])
    points[..., 3] = pack_bgr(bgr)
    return zed_cloud(points, Time(sec=8), 'zed_left_camera_frame')


def test_the_ground_of_a_coloured_cloud_is_published_as_lawn_and_not_lawn_with_class_clouds(ros):
    node, listener, grids = start(ros, [Parameter('camera_pitch', value=0.0),
                                        Parameter('camera_x', value=0.0),
                                        Parameter('publish_class_clouds', value=True)])
    lawns, classes = [], {'lawn': [], 'not_lawn': [], 'obstacle': []}
    listener.create_subscription(OccupancyGrid, 'perception/lawn_grid', lawns.append,
                                 QoSProfile(depth=10))
    for name, inbox in classes.items():
        listener.create_subscription(PointCloud2, f'perception/class_points/{name}',
                                     inbox.append, qos_profile_sensor_data)
    publisher = listener.create_publisher(PointCloud2, ZED_TOPIC, qos_profile_sensor_data)
    cloud = photo_ground_cloud()
    assert ros.spin_until(lambda: publisher.publish(cloud) or (
        lawns and classes['lawn'] and classes['not_lawn']), 10.0)
    lawn = grid_array(lawns[-1])
    assert lawns[-1].header.frame_id == 'base_link' and lawns[-1].header.stamp.sec == 8
    cols = np.arange(80) * 0.1 - 4.0 + 0.05  # cell centres, x
    rows_seen = np.flatnonzero((lawn >= 0).any(axis=1))
    near = lawn[np.ix_(rows_seen, np.flatnonzero((cols > 1.15) & (cols < 1.85)))]
    far = lawn[np.ix_(rows_seen, np.flatnonzero((cols > 2.15) & (cols < 2.85)))]
    # Colour is read on about lawn_samples pixels: all 6 400 of this cloud.
    assert (near >= 0).sum() > 50 and (far >= 0).sum() > 50
    assert (near[near >= 0] == 0).all(), 'grass cells must be lawn'
    assert (far[far >= 0] == 100).all(), 'cobble cells must not be lawn'
    # The class clouds are x, y, z float32, 12 bytes a point.
    lawn_x = np.frombuffer(bytes(classes['lawn'][-1].data), np.float32).reshape(-1, 3)[:, 0]
    other_x = np.frombuffer(bytes(classes['not_lawn'][-1].data), np.float32).reshape(-1, 3)[:, 0]
    assert len(lawn_x) and lawn_x.max() < 2.0 and len(other_x) and other_x.min() >= 2.0
    # A cloud of x, y, z only: the obstacle grid still comes, no lawn grid, and it is counted.
    plain = PointCloud2(height=1, width=400, point_step=12, row_step=4800, is_dense=True)
    plain.header.frame_id, plain.header.stamp.sec = 'zed_left_camera_frame', 9
    plain.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                    for i, n in enumerate('xyz')]
    flat = np.zeros((400, 3), dtype=np.float32)
    flat[:, 0], flat[:, 1], flat[:, 2] = np.repeat(np.linspace(1, 3, 20), 20), np.tile(
        np.linspace(-1, 1, 20), 20), -0.45
    plain.data = flat.tobytes()
    assert ros.spin_until(lambda: publisher.publish(plain) or any(
        g.header.stamp.sec == 9 for g in grids), 10.0)
    ros.spin_until(lambda: False, 0.3)
    assert node.clouds_without_colour >= 1
    assert not any(g.header.stamp.sec == 9 for g in lawns)
