"""An OccupancyGrid read in place from its CDR bytes equals what rclpy deserialises."""

from hypothesis import given, settings, strategies as st
from nav_msgs.msg import OccupancyGrid
import pytest
from rclpy.serialization import serialize_message

from ccpp_common.cdr import CdrError
from ccpp_planner.runtime.grid_cdr import read_occupancy_grid

floats = st.floats(allow_nan=False, width=64)


@settings(max_examples=60, deadline=None)
@given(frame=st.text(max_size=12), sec=st.integers(-2 ** 31, 2 ** 31 - 1),
       nanosec=st.integers(0, 999_999_999), resolution=st.floats(width=32, allow_nan=False),
       width=st.integers(0, 2 ** 32 - 1), height=st.integers(0, 2 ** 32 - 1),
       origin=st.tuples(floats, floats, floats), q=st.tuples(floats, floats, floats, floats),
       data=st.lists(st.integers(-128, 127), max_size=300))
def test_the_in_place_reader_gives_the_fields_rclpy_serialised(frame, sec, nanosec, resolution,
                                                               width, height, origin, q, data):
    grid = OccupancyGrid()
    grid.header.frame_id = frame
    grid.header.stamp.sec, grid.header.stamp.nanosec = sec, nanosec
    grid.info.resolution, grid.info.width, grid.info.height = resolution, width, height
    p, o = grid.info.origin.position, grid.info.origin.orientation
    p.x, p.y, p.z = origin
    o.x, o.y, o.z, o.w = q
    grid.data = data
    view = read_occupancy_grid(serialize_message(grid))
    assert view.frame_id == frame and view.width == width and view.height == height
    assert view.stamp == pytest.approx(sec + nanosec * 1e-9)
    assert view.resolution == pytest.approx(resolution, nan_ok=True) or resolution != resolution
    assert view.origin == origin and view.orientation == q
    assert list(view.data.cast('b')) == data


def test_truncated_or_foreign_bytes_raise_a_clear_error():
    raw = serialize_message(OccupancyGrid(data=[0] * 10))
    with pytest.raises(CdrError, match='truncated OccupancyGrid CDR'):
        read_occupancy_grid(raw[:-3])
    with pytest.raises(CdrError, match='not a little-endian CDR OccupancyGrid'):
        read_occupancy_grid(b'\x00\x00' + raw[2:])
