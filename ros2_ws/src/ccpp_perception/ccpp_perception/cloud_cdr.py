"""Read a serialized sensor_msgs/PointCloud2 without copying its point data.

rosbags' deserialize_cdr copies the data field, a tenth of the perception frame for an HD720
cloud (docs/benchmark.md, "Why the per-frame path is hand-written"). This reader walks the CDR
fields (XCDR1, little endian, as rmw writes them) and returns the data as a memoryview into the
received bytes. It reads only
PointCloud2; the bag tools keep rosbags. A test checks it against rosbags on random clouds.
"""

from dataclasses import dataclass
from typing import List

from ccpp_common.cdr import CdrError, CdrReader
from ccpp_perception.cloud_fields import CloudRejected


@dataclass
class PointFieldView:
    """One sensor_msgs/PointField."""

    name: str
    offset: int
    datatype: int
    count: int


@dataclass
class PointCloudView:
    """The fields of a sensor_msgs/PointCloud2; `data` is a view into the serialized bytes."""

    stamp_sec: int
    stamp_nanosec: int
    frame_id: str
    height: int
    width: int
    fields: List[PointFieldView]
    is_bigendian: bool
    point_step: int
    row_step: int
    data: memoryview
    is_dense: bool


def read_point_cloud(raw: bytes) -> PointCloudView:
    """Return the PointCloud2 in `raw` (serialized CDR); CloudRejected if it does not parse."""
    try:
        return _read_point_cloud(raw)
    except CdrError as error:
        raise CloudRejected(str(error), 'undecodable') from error


def _read_point_cloud(raw: bytes) -> PointCloudView:
    reader = CdrReader(raw, 'PointCloud2')
    sec, nanosec = reader.int32(), reader.uint32()
    frame_id = reader.string()
    height, width = reader.uint32(), reader.uint32()
    count = reader.uint32()
    if count > len(raw) // 9:  # each field takes at least 9 bytes: a bound for garbage counts
        raise CloudRejected(f'PointCloud2 CDR claims {count} fields in {len(raw)} bytes',
                            'undecodable')
    fields = []
    for _ in range(count):
        name = reader.string()
        offset = reader.uint32()
        datatype = reader.uint8()
        fields.append(PointFieldView(name, offset, datatype, reader.uint32()))
    is_bigendian = bool(reader.uint8())
    point_step, row_step = reader.uint32(), reader.uint32()
    data = reader.octets()
    is_dense = bool(reader.uint8())
    return PointCloudView(sec, nanosec, frame_id, height, width, fields, is_bigendian,
                          point_step, row_step, data, is_dense)
