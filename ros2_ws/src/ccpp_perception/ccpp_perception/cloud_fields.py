"""Read x, y, z out of a sensor_msgs/PointCloud2 buffer without copying, or say why not."""

from typing import Sequence

import numpy as np

FLOAT32 = 7  # sensor_msgs/PointField.FLOAT32


class CloudRejected(ValueError):
    """A cloud the pipeline cannot use; the message says why."""


def xyz_view(fields: Sequence, point_step: int, width: int, height: int, is_bigendian: bool,
             data) -> np.ndarray:
    """Return an (height, width, 3) float32 view of the x, y, z fields of a PointCloud2.

    `fields` are PointField-like objects (name, offset, datatype, count). Any layout with float32
    x, y, z at any offsets is accepted; anything else raises CloudRejected with the reason.
    """
    if width * height == 0:
        raise CloudRejected('empty cloud (width x height = 0)')
    if is_bigendian:
        raise CloudRejected('big-endian clouds are not supported')
    by_name = {f.name: f for f in fields}
    offsets = []
    for name in ('x', 'y', 'z'):
        field = by_name.get(name)
        if field is None:
            raise CloudRejected(f'no {name!r} field (fields: {sorted(by_name)})')
        if field.datatype != FLOAT32:
            raise CloudRejected(f'field {name!r} has datatype {field.datatype}, not FLOAT32 (7)')
        if field.offset + 4 > point_step:
            raise CloudRejected(f'field {name!r} at offset {field.offset} does not fit in '
                                f'point_step {point_step}')
        offsets.append(field.offset)
    if point_step % 4 or any(o % 4 for o in offsets):
        raise CloudRejected('point_step and x/y/z offsets must be multiples of 4')
    buffer = np.frombuffer(data, dtype=np.uint8)
    needed = width * height * point_step
    if buffer.size < needed:
        raise CloudRejected(f'data has {buffer.size} bytes, width x height x point_step needs '
                            f'{needed}')
    words = buffer[:needed].view(np.float32).reshape(height, width, point_step // 4)
    columns = [o // 4 for o in offsets]
    if columns == list(range(columns[0], columns[0] + 3)):
        return words[:, :, columns[0]:columns[0] + 3]  # the ZED layout: a zero-copy view
    return words[:, :, columns]
