"""Read x, y, z and colour out of a sensor_msgs/PointCloud2 buffer without copying, or say why not.

Colour is the ZED's packed rgb: a float32 whose bits are 0x00RRGGBB (PCL's rgba the same, as
UINT32); pack_bgr and unpack_bgr convert it from and to B, G, R bytes.
"""

from typing import Optional, Sequence

import numpy as np

UINT32, FLOAT32 = 6, 7  # sensor_msgs/PointField datatypes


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
    words = point_words(point_step, width, height, data, row_step)
    columns = [o // 4 for o in offsets]
    if columns == list(range(columns[0], columns[0] + 3)):
        return words[:, :, columns[0]:columns[0] + 3]  # the ZED layout: a zero-copy view
    return words[:, :, columns]


def point_words(point_step: int, width: int, height: int, data, row_step: int = 0) -> np.ndarray:
    """Return a read-only (height, width, point_step / 4) float32 view of a cloud's points.

    Rows start `row_step` bytes apart (0: no padding); the layout must have been checked (as
    xyz_view checks it).
    """
    row_step = row_step or width * point_step
    needed = (height - 1) * row_step + width * point_step
    flat = np.frombuffer(data, dtype=np.uint8)[:needed].view(np.float32)
    return np.lib.stride_tricks.as_strided(flat, shape=(height, width, point_step // 4),
                                           strides=(row_step, point_step, 4), writeable=False)


def rgb_view(fields: Sequence, point_step: int, width: int, height: int, data,
             row_step: int = 0) -> Optional[np.ndarray]:
    """Return an (height, width) float32 view of a cloud's packed `rgb` or `rgba`, or None.

    None when the cloud has no such 4-byte field (a cloud of x, y, z only). The layout must have
    been checked by xyz_view on the same cloud.
    """
    by_name = {f.name: f for f in fields}
    field = by_name.get('rgb') or by_name.get('rgba')
    if (field is None or field.datatype not in (FLOAT32, UINT32) or field.offset % 4
            or field.offset + 4 > point_step):
        return None
    return point_words(point_step, width, height, data, row_step)[:, :, field.offset // 4]


def pack_bgr(bgr: np.ndarray) -> np.ndarray:
    """Return the packed rgb floats (bits 0x00RRGGBB) of (..., 3) B, G, R values (0-255)."""
    b, g, r = (np.asarray(bgr)[..., i].astype(np.uint32) for i in range(3))
    return ((r << 16) | (g << 8) | b).view(np.float32)


def unpack_bgr(words: np.ndarray) -> np.ndarray:
    """Return (..., 3) B, G, R bytes of packed rgb floats (the inverse of pack_bgr)."""
    return np.ascontiguousarray(words, dtype=np.float32).view(np.uint8).reshape(
        words.shape + (4,))[..., :3]
