"""Read serialized ROS 2 messages in place: the CDR primitives (XCDR1, little endian).

For the nodes that look at a message before, or instead of, deserialising it, as rmw writes it.

rclpy's deserialisation copies every array into Python objects: for a 14.7 MB cloud or a
25-million-cell grid that is most of a frame (docs/benchmark.md). A reader returns the arrays as
memoryviews into the received bytes. Positions are relative to the end of the 4-byte
encapsulation header.
"""

import struct

CDR_LITTLE_ENDIAN = b'\x00\x01'


class CdrError(ValueError):
    """The bytes are not the message they should be (truncated, another encoding)."""


class CdrReader:
    """CDR primitives over a serialized message."""

    def __init__(self, raw: bytes, what: str) -> None:
        if len(raw) < 4 or bytes(raw[:2]) != CDR_LITTLE_ENDIAN:
            raise CdrError(f'not a little-endian CDR {what} (encapsulation header '
                           f'{bytes(raw[:2]).hex() or "missing"})')
        self.raw = memoryview(raw)
        self.what = what
        self.position = 4

    def _align(self, size: int) -> None:
        self.position += -(self.position - 4) % size

    def _take(self, size: int) -> int:
        start = self.position
        if start + size > len(self.raw):
            raise CdrError(f'truncated {self.what} CDR: {len(self.raw)} bytes')
        self.position += size
        return start

    def uint32(self) -> int:
        self._align(4)
        return struct.unpack_from('<I', self.raw, self._take(4))[0]

    def int32(self) -> int:
        self._align(4)
        return struct.unpack_from('<i', self.raw, self._take(4))[0]

    def float32(self) -> float:
        self._align(4)
        return struct.unpack_from('<f', self.raw, self._take(4))[0]

    def float64(self) -> float:
        self._align(8)
        return struct.unpack_from('<d', self.raw, self._take(8))[0]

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
