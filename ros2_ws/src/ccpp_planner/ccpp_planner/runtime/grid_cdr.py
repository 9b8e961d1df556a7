"""Read a serialized nav_msgs/OccupancyGrid in place, so that its size is known before its data.

planner_node checks a grid's header and info before it touches the cells: a 5000 x 5000 grid
deserialised by rclpy blocked the control loop for over a control period (docs/benchmark.md),
read here it costs nothing until it is dropped. The cells are a memoryview into the bytes.
"""

from typing import NamedTuple, Tuple

from ccpp_common.cdr import CdrReader


class GridView(NamedTuple):
    """The fields of an OccupancyGrid that the planner reads; `data` views the bytes."""

    stamp: float
    frame_id: str
    resolution: float
    width: int
    height: int
    origin: Tuple[float, float, float]
    orientation: Tuple[float, float, float, float]
    data: memoryview


def read_occupancy_grid(raw: bytes) -> GridView:
    """Return the OccupancyGrid in `raw` (serialized CDR); raise CdrError if it does not parse."""
    reader = CdrReader(raw, 'OccupancyGrid')
    stamp = reader.int32() + reader.uint32() * 1e-9
    frame_id = reader.string()
    reader.int32(), reader.uint32()  # map_load_time
    resolution = reader.float32()
    width, height = reader.uint32(), reader.uint32()
    origin = (reader.float64(), reader.float64(), reader.float64())
    orientation = (reader.float64(), reader.float64(), reader.float64(), reader.float64())
    data = reader.octets()
    return GridView(stamp, frame_id, resolution, width, height, origin, orientation, data)
