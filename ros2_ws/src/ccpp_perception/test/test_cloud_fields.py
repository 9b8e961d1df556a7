"""Any cloud with float32 x, y, z at any offsets is read; anything else is rejected, with why."""

from types import SimpleNamespace as Field

import numpy as np
import pytest

from ccpp_perception.cloud_fields import CloudRejected, FLOAT32, xyz_view

ZED_FIELDS = [Field(name=n, offset=4 * i, datatype=FLOAT32, count=1)
              for i, n in enumerate(('x', 'y', 'z', 'rgb'))]


def test_zed_layout_is_read_as_a_zero_copy_view():
    points = np.arange(2 * 3 * 4, dtype=np.float32).reshape(2, 3, 4)
    xyz = xyz_view(ZED_FIELDS, 16, 3, 2, False, points.tobytes())
    assert xyz.shape == (2, 3, 3)
    assert xyz[1, 2].tolist() == [20.0, 21.0, 22.0]


def test_fields_at_other_offsets_and_orders_are_read():
    fields = [Field(name='rgb', offset=0, datatype=FLOAT32, count=1),
              Field(name='z', offset=4, datatype=FLOAT32, count=1),
              Field(name='x', offset=12, datatype=FLOAT32, count=1),
              Field(name='y', offset=16, datatype=FLOAT32, count=1)]
    words = np.array([[9, 3, 0, 1, 2], [9, 6, 0, 4, 5]], dtype=np.float32)
    xyz = xyz_view(fields, 20, 2, 1, False, words.tobytes())
    assert xyz.reshape(-1, 3).tolist() == [[1, 2, 3], [4, 5, 6]]


@pytest.mark.parametrize('fields, step, width, big_endian, data, reason', [
    (ZED_FIELDS[:2], 16, 1, False, bytes(16), "no 'z' field"),
    ([Field(name='x', offset=0, datatype=8, count=1)] + ZED_FIELDS[1:], 16, 1, False,
     bytes(16), 'datatype 8'),
    (ZED_FIELDS, 16, 1, True, bytes(16), 'big-endian'),
    (ZED_FIELDS, 16, 2, False, bytes(16), 'data has 16 bytes'),
    (ZED_FIELDS, 16, 0, False, b'', 'empty'),
    (ZED_FIELDS, 8, 1, False, bytes(8), 'does not fit'),
])
def test_unusable_clouds_are_rejected_with_the_reason(fields, step, width, big_endian, data,
                                                      reason):
    with pytest.raises(CloudRejected, match=reason):
        xyz_view(fields, step, width, 1, big_endian, data)


def test_padding_at_the_end_of_each_row_is_never_read_as_points():
    points = np.arange(2 * 3 * 4, dtype=np.float32).reshape(2, 3, 4)  # 2 rows of 3 ZED points
    padding = np.full((2, 5), 1e6, dtype=np.float32)  # 20 garbage bytes after each row
    rows = np.concatenate([points.reshape(2, 12), padding], axis=1)
    xyz = xyz_view(ZED_FIELDS, 16, 3, 2, False, rows.tobytes(), row_step=48 + 20)
    assert xyz.shape == (2, 3, 3) and (xyz == points[:, :, :3]).all()
    # The last row needs no padding after it.
    xyz = xyz_view(ZED_FIELDS, 16, 3, 2, False, rows.tobytes()[:-20], row_step=68)
    assert (xyz == points[:, :, :3]).all()


def test_a_row_step_shorter_than_a_row_is_rejected():
    with pytest.raises(CloudRejected, match='row_step 32 is less than width x point_step = 48'):
        xyz_view(ZED_FIELDS, 16, 3, 2, False, bytes(96), row_step=32)
