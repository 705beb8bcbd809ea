"""The simulated-era Comtal Vision One/20 host channel over USB bulk
transfers (docs/protocols/comtal.md): message framing, command words and
replies. No I/O. Little-endian throughout, as on the VAX hosts."""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from enum import IntEnum

from devices.errors import ProtocolError

WIDTH = HEIGHT = 512
PLANES = 4  # red, green, blue, overlay
OVERLAY = 3
VENDOR_ID, PRODUCT_ID = 0x1F1E, 0x0120
IDENTITY = "COMTAL VISION ONE/20 512x512x24 OVERLAY V1"
HEADER = struct.Struct("<HHII")  # code, mode, count, crc32
REPLY = struct.Struct("<HHHHII")  # status, code, mode, reserved, count, crc32
CHANNEL_ORDER = (1, 0, 2)  # colour maps are loaded green, red, blue
# The most data a message may carry: a whole plane, and room to spare.
LARGEST_DATA = WIDTH * HEIGHT + 64


class Code(IntEnum):
    CONTROL = 3  # no DMA
    WRITE = 5  # DMA write: rectangle, pixels
    COLOR_MAP = 6
    READ = 7


class Mode(IntEnum):
    """Command fields (bits 13-15 of the mode word); the plane goes in bits
    11-12, a colour-map channel in bits 8-9, a fill value in bits 0-7."""

    PIXELS = 0x0000  # code WRITE, | plane << 11
    RECTANGLE = 0x6000  # code WRITE, | plane << 11
    COLOR_MAP = 0x2000  # code COLOR_MAP or READ, | channel << 8
    RESET = 0x0000  # code CONTROL
    ROUTE = 0xA000  # code CONTROL
    CLEAR = 0xE000  # code CONTROL, | plane << 11 | value
    READ_RECTANGLE = 0x4000  # code READ, | plane << 11
    CHECKSUM = 0x6000  # code READ, | plane << 11
    STATUS = 0xA000  # code READ
    IDENTIFY = 0xC000  # code READ


COMMAND_BITS = 0xE000

COMMANDS = (
    (Code.WRITE, Mode.RECTANGLE),
    (Code.WRITE, Mode.PIXELS),
    (Code.COLOR_MAP, Mode.COLOR_MAP),
    (Code.CONTROL, Mode.RESET),
    (Code.CONTROL, Mode.ROUTE),
    (Code.CONTROL, Mode.CLEAR),
    (Code.READ, Mode.READ_RECTANGLE),
    (Code.READ, Mode.CHECKSUM),
    (Code.READ, Mode.COLOR_MAP),
    (Code.READ, Mode.STATUS),
    (Code.READ, Mode.IDENTIFY),
)
"""Every command of the protocol: its code and command field."""


def plane_bits(plane: int) -> int:
    return plane << 11


def channel_bits(channel: int) -> int:
    return channel << 8


class Status(IntEnum):
    OK = 0
    CHECKSUM = 1
    UNKNOWN = 2
    BAD_LENGTH = 3
    OUT_OF_RANGE = 4
    BUSY = 5


LOST = 0x0001


def message(code: int, mode: int, data: bytes = b"") -> bytes:
    """A host message: the 12-byte header and the data."""
    return HEADER.pack(code, mode, len(data), zlib.crc32(data) if data else 0) + data


def reply(status: int, code: int, mode: int, data: bytes = b"") -> bytes:
    """A device reply: the 16-byte header and the data."""
    return REPLY.pack(status, code, mode, 0, len(data), zlib.crc32(data) if data else 0) + data


@dataclass(frozen=True)
class Reply:
    status: int
    code: int
    mode: int
    data: bytes


def parse_reply_header(header: bytes) -> tuple[int, int, int, int, int]:
    status, code, mode, reserved, count, crc = REPLY.unpack(header)
    if reserved != 0:
        raise ProtocolError(f"reserved word 0x{reserved:04x} in a reply header")
    if count > WIDTH * HEIGHT * 2:
        raise ProtocolError(f"a reply of {count} bytes")
    return status, code, mode, count, crc


def rectangle_words(x: int, y: int, width: int, height: int) -> bytes:
    """SET RECTANGLE's data: x0, 512 - (y + h), x1, 511 - y as int16; the
    device counts rows from the bottom."""
    return struct.pack("<hhhh", x, HEIGHT - (y + height), x + width - 1, HEIGHT - 1 - y)


def rectangle_from_words(data: bytes) -> tuple[int, int, int, int]:
    """(x, y, width, height) in host terms (rows from the top)."""
    x0, bottom, x1, top = struct.unpack("<hhhh", data)
    return x0, HEIGHT - 1 - top, x1 - x0 + 1, top - bottom + 1


def color_map_words(values: bytes | list[int]) -> bytes:
    """256 values 0-255 as int16."""
    return struct.pack("<256h", *values)


@dataclass(frozen=True)
class DeviceStatus:
    lost: bool
    busy: bool
    route: tuple[int, int, int]


def parse_status(data: bytes) -> DeviceStatus:
    if len(data) != 16:
        raise ProtocolError(f"expected a STATUS reply of 16 bytes, got {len(data)}")
    flags, width, height, planes, red, green, blue, _ = struct.unpack("<8h", data)
    if (width, height, planes) != (WIDTH, HEIGHT, PLANES):
        raise ProtocolError(
            f"a {width}x{height} device with {planes} planes is not a Vision One/20"
        )
    return DeviceStatus(bool(flags & LOST), bool(flags & 2), (red, green, blue))
