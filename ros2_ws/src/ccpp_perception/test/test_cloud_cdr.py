"""The in-place PointCloud2 reader agrees with rosbags and rejects bytes that do not parse."""

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import PointCloud2, PointField

from ccpp_perception.cloud_cdr import read_point_cloud
from ccpp_perception.cloud_fields import CloudRejected

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
names = st.text(st.characters(min_codepoint=97, max_codepoint=122), min_size=0, max_size=7)


@settings(max_examples=60, deadline=None)
@given(frame_id=names, field_names=st.lists(names, max_size=5), height=st.integers(0, 3),
       width=st.integers(0, 5), point_step=st.integers(0, 24), extra=st.integers(0, 9),
       bigendian=st.booleans(), dense=st.booleans(), sec=st.integers(-2**31, 2**31 - 1))
def test_every_field_reads_as_rosbags_reads_it(frame_id, field_names, height, width, point_step,
                                               extra, bigendian, dense, sec):
    cloud = PointCloud2(height=height, width=width, point_step=point_step,
                        row_step=point_step * width, is_bigendian=bigendian, is_dense=dense)
    cloud.header.frame_id = frame_id
    cloud.header.stamp.sec, cloud.header.stamp.nanosec = sec, 7
    cloud.fields = [PointField(name=n, offset=i, datatype=1 + i % 8, count=i + 1)
                    for i, n in enumerate(field_names)]
    cloud.data = bytes(range(256))[:(height * width * point_step + extra) % 256]
    raw = serialize_message(cloud)
    ours = read_point_cloud(raw)
    theirs = TYPESTORE.deserialize_cdr(raw, 'sensor_msgs/msg/PointCloud2')
    assert (ours.stamp_sec, ours.stamp_nanosec, ours.frame_id) == (
        theirs.header.stamp.sec, theirs.header.stamp.nanosec, theirs.header.frame_id)
    assert (ours.height, ours.width, ours.point_step, ours.row_step, ours.is_bigendian,
            ours.is_dense) == (theirs.height, theirs.width, theirs.point_step, theirs.row_step,
                               theirs.is_bigendian, theirs.is_dense)
    assert [(f.name, f.offset, f.datatype, f.count) for f in ours.fields] == [
        (f.name, f.offset, f.datatype, f.count) for f in theirs.fields]
    assert bytes(ours.data) == theirs.data.tobytes()


def test_the_points_are_not_copied():
    cloud = PointCloud2(height=1, width=2, point_step=16, row_step=32)
    cloud.data = np.arange(8, dtype=np.float32).tobytes()
    raw = serialize_message(cloud)
    data = np.frombuffer(read_point_cloud(raw).data, dtype=np.uint8)
    assert np.shares_memory(data, np.frombuffer(raw, dtype=np.uint8))


@pytest.mark.parametrize('cut', [0, 3, 10, 30, -1])
def test_truncated_or_foreign_bytes_are_rejected_with_a_reason(cut):
    cloud = PointCloud2(height=1, width=2, point_step=16, row_step=32)
    cloud.fields = [PointField(name='x', offset=0, datatype=7, count=1)]
    cloud.data = bytes(32)
    raw = serialize_message(cloud)
    with pytest.raises(CloudRejected, match='CDR'):
        read_point_cloud(raw[:cut])
    with pytest.raises(CloudRejected, match='little-endian'):
        read_point_cloud(b'\x00\x00' + raw[2:])
