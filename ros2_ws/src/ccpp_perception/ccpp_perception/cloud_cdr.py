"""Read a serialized sensor_msgs/PointCloud2 without copying its point data.

rosbags' deserialize_cdr copies the data field, a tenth of the perception frame for an HD720
cloud (docs/benchmark.md, "Why the per-frame path is hand-written"). This reader walks the CDR
fields (XCDR1, little endian, as rmw writes them) and returns the data as a memoryview into the
received bytes. It reads only
PointCloud2; the bag tools keep rosbags. A test checks it against rosbags on random clouds.
"""

from dataclasses import dataclass
import struct
from typing import List

from ccpp_perception.cloud_fields import CloudRejected

CDR_LITTLE_ENDIAN = b'\x00\x01'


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


class _Reader:
    """CDR primitives over a buffer; positions are relative to the end of the 4-byte header."""

    def __init__(self, raw: bytes) -> None:
        self.raw = memoryview(raw)
        self.position = 4

    def _align(self, size: int) -> None:
        self.position += -(self.position - 4) % size

    def _take(self, size: int) -> int:
        start = self.position
        if start + size > len(self.raw):
            raise CloudRejected(f'truncated PointCloud2 CDR: {len(self.raw)} bytes')
        self.position += size
        return start

    def uint32(self) -> int:
        self._align(4)
        return struct.unpack_from('<I', self.raw, self._take(4))[0]

    def int32(self) -> int:
        self._align(4)
        return struct.unpack_from('<i', self.raw, self._take(4))[0]

    def uint8(self) -> int:
        return self.raw[self._take(1)]

    def string(self) -> str:
        length = self.uint32()  # includes the terminating NUL
        start = self._take(length)
        return bytes(self.raw[start:start + max(length - 1, 0)]).decode('utf-8', 'replace')

    def octets(self) -> memoryview:
        length = self.uint32()
        start = self._take(length)
        return self.raw[start:start + length]


def read_point_cloud(raw: bytes) -> PointCloudView:
    """Return the PointCloud2 in `raw` (serialized CDR); CloudRejected if it does not parse."""
    if len(raw) < 4 or bytes(raw[:2]) != CDR_LITTLE_ENDIAN:
        raise CloudRejected('not a little-endian CDR PointCloud2 (encapsulation header '
                            f'{bytes(raw[:2]).hex() or "missing"})')
    reader = _Reader(raw)
    sec, nanosec = reader.int32(), reader.uint32()
    frame_id = reader.string()
    height, width = reader.uint32(), reader.uint32()
    count = reader.uint32()
    if count > len(raw) // 9:  # each field takes at least 9 bytes: a bound for garbage counts
        raise CloudRejected(f'PointCloud2 CDR claims {count} fields in {len(raw)} bytes')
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
