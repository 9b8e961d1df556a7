"""Read x, y, z out of a sensor_msgs/PointCloud2 buffer without copying, or say why not."""

from typing import Sequence

import numpy as np

FLOAT32 = 7  # sensor_msgs/PointField.FLOAT32


class CloudRejected(ValueError):
    """A cloud the pipeline cannot use; the message says why, `kind` names the reason's count."""

    def __init__(self, message: str, kind: str) -> None:
        super().__init__(message)
        self.kind = kind


def xyz_view(fields: Sequence, point_step: int, width: int, height: int, is_bigendian: bool,
             data, row_step: int = 0) -> np.ndarray:
    """Return an (height, width, 3) float32 view of the x, y, z fields of a PointCloud2.

    `fields` are PointField-like objects (name, offset, datatype, count). Any layout with float32
    x, y, z at any offsets is accepted; anything else raises CloudRejected with the reason.
    Rows start `row_step` bytes apart (0: width x point_step, no padding); the message allows
    padding at the end of each row, and the padding is never read as points.
    """
    if width * height == 0:
        raise CloudRejected('empty cloud (width x height = 0)', 'empty')
    if is_bigendian:
        raise CloudRejected('big-endian clouds are not supported', 'big-endian')
    by_name = {f.name: f for f in fields}
    offsets = []
    for name in ('x', 'y', 'z'):
        field = by_name.get(name)
        if field is None:
            raise CloudRejected(f'no {name!r} field (fields: {sorted(by_name)})',
                                'missing x, y or z')
        if field.datatype != FLOAT32:
            raise CloudRejected(f'field {name!r} has datatype {field.datatype}, not FLOAT32 (7)',
                                'x, y or z not float32')
        if field.offset + 4 > point_step:
            raise CloudRejected(f'field {name!r} at offset {field.offset} does not fit in '
                                f'point_step {point_step}', 'field outside the point')
        offsets.append(field.offset)
    if point_step % 4 or any(o % 4 for o in offsets):
        raise CloudRejected('point_step and x/y/z offsets must be multiples of 4', 'misaligned')
    row_step = row_step or width * point_step
    if row_step < width * point_step or row_step % 4:
        raise CloudRejected(f'row_step {row_step} is less than width x point_step = '
                            f'{width * point_step}, or not a multiple of 4', 'row_step')
    buffer = np.frombuffer(data, dtype=np.uint8)
    needed = (height - 1) * row_step + width * point_step
    if buffer.size < needed:
        raise CloudRejected(f'data has {buffer.size} bytes, {height} rows of row_step '
                            f'{row_step} with {width} points of point_step {point_step} need '
                            f'{needed}', 'data too short')
    flat = buffer[:needed].view(np.float32)
    words = np.lib.stride_tricks.as_strided(flat, shape=(height, width, point_step // 4),
                                            strides=(row_step, point_step, 4), writeable=False)
    columns = [o // 4 for o in offsets]
    if columns == list(range(columns[0], columns[0] + 3)):
        return words[:, :, columns[0]:columns[0] + 3]  # the ZED layout: a zero-copy view
    return words[:, :, columns]
