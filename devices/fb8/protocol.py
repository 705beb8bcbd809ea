"""The 8-bit frame buffer's byte protocol (docs/protocols/fb8.md): packet
framing, opcodes, and the encoding of every command and reply. No I/O."""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass
from enum import IntEnum

from devices.errors import ProtocolError

WIDTH = HEIGHT = 512
SOH, ACK, NAK = 0x01, 0x06, 0x15
LARGEST_PAYLOAD = 4096 + 8
BLOCK_PIXELS = 4096
IDENTITY = "PORTRAY FB8 512x512x8 LUT256 V1"


class Opcode(IntEnum):
    MOVABS = 0x01
    FLOOD = 0x07
    IDENT = 0x10
    STATUS = 0x11
    RESET = 0x12
    LUT8 = 0x1C
    LUTRMP = 0x1D
    LUTBLK = 0x1E
    PIXELS = 0x28
    RUNS = 0x29
    READ = 0x30
    READLUT = 0x31
    CHECKSUM = 0x32
    WRMASK = 0x9D


class Refusal(IntEnum):
    """NAK codes."""

    CHECKSUM = 1
    UNKNOWN_OPCODE = 2
    BAD_LENGTH = 3
    OUT_OF_RANGE = 4
    BUSY = 5


STATUS_LOST = 0x01
STATUS_BUSY = 0x02


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF)."""
    return binascii.crc_hqx(data, 0xFFFF)


def packet(opcode: int, payload: bytes = b"") -> bytes:
    """A host packet: SOH, opcode, length (u16 BE), payload, CRC-16 (BE)
    over opcode, length and payload."""
    body = struct.pack(">BH", opcode, len(payload)) + payload
    return bytes((SOH,)) + body + struct.pack(">H", crc16(body))


def reply(status: int, opcode: int, payload: bytes = b"") -> bytes:
    """A device reply: status (ACK or NAK), opcode, length, payload, CRC-16
    over all of it."""
    body = struct.pack(">BBH", status, opcode, len(payload)) + payload
    return body + struct.pack(">H", crc16(body))


@dataclass(frozen=True)
class Reply:
    status: int
    opcode: int
    payload: bytes


def parse_reply(header: bytes, rest: bytes) -> Reply:
    """A reply from its 4-byte header and the ``length + 2`` bytes after."""
    status, opcode, length = struct.unpack(">BBH", header)
    if len(rest) != length + 2:
        raise ProtocolError(f"expected {length + 2} bytes after the header, got {len(rest)}")
    (check,) = struct.unpack(">H", rest[-2:])
    if check != crc16(header + rest[:-2]):
        raise ProtocolError("the reply's CRC-16 does not match")
    if status not in (ACK, NAK):
        raise ProtocolError(f"status byte 0x{status:02x} is neither ACK nor NAK")
    return Reply(status, opcode, rest[:-2])


def region(x: int, y: int, rows: int, columns: int) -> bytes:
    return struct.pack(">HHHH", x, y, rows, columns)


@dataclass(frozen=True)
class Status:
    lost: bool
    busy: bool
    mask: int
    x: int
    y: int


def parse_status(payload: bytes) -> Status:
    if len(payload) != 6:
        raise ProtocolError(f"expected a STATUS reply of 6 bytes, got {len(payload)}")
    flags, mask, x, y = struct.unpack(">BBHH", payload)
    return Status(bool(flags & STATUS_LOST), bool(flags & STATUS_BUSY), mask, x, y)
