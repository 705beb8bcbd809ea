"""The Comtal protocol as exact dialogues: every command's message from the
driver and the simulated device's reply, then malformed replies."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from devices.comtal import ComtalDriver
from devices.comtal.protocol import (
    IDENTITY,
    Code,
    Mode,
    Status,
    channel_bits,
    message,
    plane_bits,
    rectangle_from_words,
    rectangle_words,
    reply,
)
from devices.errors import DeviceError
from devices.scripted import ScriptedTransport
from devices.sim.comtal import ComtalSimulator

IDENTITY_MAP = struct.pack("<256h", *range(256))


def test_framing_by_hand() -> None:
    assert message(Code.READ, Mode.IDENTIFY) == bytes.fromhex("07 00 00 c0 00000000 00000000")
    words = rectangle_words(10, 20, 100, 50)
    assert words == struct.pack("<4h", 10, 442, 109, 491)
    assert rectangle_from_words(words) == (10, 20, 100, 50)
    data = b"\x01\x02"
    assert message(Code.WRITE, 0, data) == struct.pack("<HHII", 5, 0, 2, zlib.crc32(data)) + data


def device_answer(*messages: bytes) -> tuple[ComtalSimulator, bytes]:
    device = ComtalSimulator()
    for data in messages:
        device.receive(data)
    return device, b"".join(device.replies)


def ok(code: int, mode: int, data: bytes = b"") -> bytes:
    return reply(Status.OK, code, mode, data)


STATUS_FRESH = struct.pack("<8h", 1, 512, 512, 4, 0, 1, 2, 0)


@pytest.mark.parametrize(
    ("name", "call", "sent", "answered"),
    [
        (
            "IDENTIFY",
            lambda d: d.identify(),
            message(Code.READ, Mode.IDENTIFY),
            ok(Code.READ, Mode.IDENTIFY, IDENTITY.encode()),
        ),
        (
            "STATUS",
            lambda d: d.status(),
            message(Code.READ, Mode.STATUS),
            ok(Code.READ, Mode.STATUS, STATUS_FRESH),
        ),
        (
            "RESET",
            lambda d: d.reset(),
            message(Code.CONTROL, Mode.RESET),
            ok(Code.CONTROL, Mode.RESET),
        ),
        (
            "CLEAR",
            lambda d: d.clear_plane(2, 0x40),
            message(Code.CONTROL, Mode.CLEAR | plane_bits(2) | 0x40),
            ok(Code.CONTROL, 0xE000 | 0x1000 | 0x40),
        ),
        (
            "ROUTE",
            lambda d: d.route(0, 0, 0),
            message(Code.CONTROL, Mode.ROUTE, bytes(6)),
            ok(Code.CONTROL, Mode.ROUTE),
        ),
        (
            "SET RECTANGLE",
            lambda d: d.set_rectangle(1, 10, 20, 100, 50),
            message(Code.WRITE, 0x6800, bytes.fromhex("0a00 ba01 6d00 eb01")),
            ok(Code.WRITE, 0x6800),
        ),
        (
            "COLOR MAP",
            lambda d: d.write_color_map(1, np.arange(256)),
            message(Code.COLOR_MAP, 0x2100, IDENTITY_MAP),
            ok(Code.COLOR_MAP, 0x2100),
        ),
        (
            "READ COLOR MAP",
            lambda d: d.read_color_map(2),
            message(Code.READ, 0x2200),
            ok(Code.READ, 0x2200, IDENTITY_MAP),
        ),
    ],
)
def test_each_command_byte_by_byte(name: str, call: object, sent: bytes, answered: bytes) -> None:
    transport = ScriptedTransport([(sent, answered)])
    call(ComtalDriver(transport))  # type: ignore[operator]
    assert transport.finished, name
    assert device_answer(sent)[1] == answered, name


def test_pixels_read_and_checksum_byte_by_byte() -> None:
    block = np.arange(12, dtype=np.uint8).reshape(3, 4)
    rectangle = message(Code.WRITE, Mode.RECTANGLE | plane_bits(0), rectangle_words(2, 5, 4, 3))
    pixels = message(Code.WRITE, Mode.PIXELS | plane_bits(0), block.tobytes())
    read = message(Code.READ, Mode.READ_RECTANGLE | plane_bits(0))
    checksum = message(Code.READ, Mode.CHECKSUM | plane_bits(0))
    transport = ScriptedTransport(
        [(rectangle, ok(Code.WRITE, 0x6000)), (pixels, ok(Code.WRITE, 0x0000))]
    )
    ComtalDriver(transport).write_plane(0, block, 2, 5)
    assert transport.finished
    device, answer = device_answer(rectangle, pixels, read, checksum)
    assert answer == (
        ok(Code.WRITE, 0x6000)
        + ok(Code.WRITE, 0x0000)
        + ok(Code.READ, 0x4000, block.tobytes())
        + ok(Code.READ, 0x6000, struct.pack("<I", zlib.crc32(block.tobytes())))
    )
    assert np.array_equal(device.planes[0, 5:8, 2:6], block)
    transport = ScriptedTransport(
        [(rectangle, ok(Code.WRITE, 0x6000)), (read, ok(Code.READ, 0x4000, block.tobytes()))]
    )
    assert np.array_equal(ComtalDriver(transport).read_plane(0, 2, 5, 4, 3), block)


def test_device_refusals() -> None:
    damaged = bytearray(message(Code.WRITE, Mode.PIXELS, bytes(512 * 512)))
    damaged[100] ^= 1
    cases = [
        (bytes(damaged), reply(Status.CHECKSUM, Code.WRITE, Mode.PIXELS)),
        (message(Code.READ, 0x8000), reply(Status.UNKNOWN, Code.READ, 0x8000)),
        (
            message(Code.WRITE, Mode.PIXELS, bytes(10)),
            reply(Status.BAD_LENGTH, Code.WRITE, Mode.PIXELS),
        ),
        (
            message(Code.WRITE, Mode.RECTANGLE, rectangle_words(500, 0, 20, 10)),
            reply(Status.OUT_OF_RANGE, Code.WRITE, Mode.RECTANGLE),
        ),
        (
            message(Code.COLOR_MAP, Mode.COLOR_MAP | channel_bits(3), IDENTITY_MAP),
            reply(Status.OUT_OF_RANGE, Code.COLOR_MAP, 0x2300),
        ),
        (
            message(Code.CONTROL, Mode.ROUTE, struct.pack("<3h", 0, 1, 3)),
            reply(Status.OUT_OF_RANGE, Code.CONTROL, Mode.ROUTE),
        ),
    ]
    for sent, expected in cases:
        assert device_answer(sent)[1] == expected, sent[:12].hex(" ")


def test_malformed_replies_are_retried_then_reported() -> None:
    sent = message(Code.READ, Mode.IDENTIFY)
    good = ok(Code.READ, Mode.IDENTIFY, IDENTITY.encode())
    damaged = bytearray(good)
    damaged[20] ^= 4
    other = ok(Code.READ, Mode.STATUS, STATUS_FRESH)
    busy = reply(Status.BUSY, Code.READ, Mode.IDENTIFY)
    odd_header = bytearray(good)
    odd_header[6] = 1
    transport = ScriptedTransport(
        [
            (sent, bytes(damaged)),
            (sent, other),
            (sent, busy),
            (sent, None),
            (sent, bytes(odd_header)),
            (sent, good),
        ]
    )
    driver = ComtalDriver(transport, resync_delay=0.0)
    assert driver.identify() == IDENTITY
    assert driver.resent == 5
    transport = ScriptedTransport([(sent, None)] * 6)
    with pytest.raises(DeviceError, match="no valid reply to IDENTIFY after 6 tries"):
        ComtalDriver(transport, resync_delay=0.0).identify()
    transport = ScriptedTransport([(sent, reply(Status.UNKNOWN, Code.READ, Mode.IDENTIFY))])
    with pytest.raises(DeviceError, match=r"IDENTIFY refused .UNKNOWN."):
        ComtalDriver(transport).identify()
