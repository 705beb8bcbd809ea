"""The 8-bit frame buffer's protocol as exact dialogues: every command's
bytes from the driver and the simulated device's bytes back, then
malformed replies."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from devices.errors import DeviceError
from devices.fb8 import Fb8Driver
from devices.fb8.protocol import ACK, IDENTITY, NAK, Opcode, crc16, packet, reply
from devices.scripted import ScriptedTransport
from devices.sim.fb8 import Fb8Simulator


def test_crc16_is_ccitt_false() -> None:
    assert crc16(b"123456789") == 0x29B1  # the catalogue check value


def test_framing_by_hand() -> None:
    assert packet(Opcode.IDENT) == bytes.fromhex("01 10 00 00 8f ff")
    assert packet(Opcode.MOVABS, struct.pack(">HH", 3, 4)) == bytes.fromhex(
        "01 01 00 04 00 03 00 04 d9 7d"
    )
    body = bytes.fromhex("06 10 00 1f") + IDENTITY.encode()
    assert reply(ACK, Opcode.IDENT, IDENTITY.encode()) == body + struct.pack(">H", crc16(body))


def device_answer(*packets: bytes) -> tuple[Fb8Simulator, bytes]:
    """Feeds packets to a fresh simulated device; returns it and its answer."""
    out = bytearray()
    device = Fb8Simulator(out.extend)
    for data in packets:
        device.receive(data)
    return device, bytes(out)


def ack(opcode: Opcode, payload: bytes = b"") -> bytes:
    return reply(ACK, opcode, payload)


def nak(opcode: int, reason: int) -> bytes:
    return reply(NAK, opcode, bytes((reason,)))


GREY = np.repeat(np.arange(256, dtype=np.uint8)[:, None], 3, axis=1)


@pytest.mark.parametrize(
    ("name", "call", "sent", "answered"),
    [
        (
            "IDENT",
            lambda d: d.identify(),
            packet(Opcode.IDENT),
            ack(Opcode.IDENT, IDENTITY.encode()),
        ),
        (
            "STATUS",
            lambda d: d.status(),
            packet(Opcode.STATUS),
            ack(Opcode.STATUS, bytes.fromhex("01 ff 0000 0000")),
        ),
        ("RESET", lambda d: d.reset(), packet(Opcode.RESET), ack(Opcode.RESET)),
        (
            "MOVABS",
            lambda d: d.move(3, 4),
            packet(Opcode.MOVABS, bytes.fromhex("0003 0004")),
            ack(Opcode.MOVABS),
        ),
        ("WRMASK", lambda d: d.set_mask(0x0F), packet(Opcode.WRMASK, b"\x0f"), ack(Opcode.WRMASK)),
        ("FLOOD", lambda d: d.clear(7), packet(Opcode.FLOOD, b"\x07"), ack(Opcode.FLOOD)),
        (
            "LUT8",
            lambda d: d.set_lut_entry(5, (1, 2, 3)),
            packet(Opcode.LUT8, bytes((5, 1, 2, 3))),
            ack(Opcode.LUT8),
        ),
        (
            "LUTRMP",
            lambda d: d.lut_ramp(0, 255, (0, 0, 0), (255, 128, 0)),
            packet(Opcode.LUTRMP, bytes((0, 255, 0, 0, 0, 255, 128, 0))),
            ack(Opcode.LUTRMP),
        ),
        (
            "LUTBLK",
            lambda d: d.write_lut(GREY),
            packet(Opcode.LUTBLK, b"\x00" + GREY.tobytes()),
            ack(Opcode.LUTBLK),
        ),
        (
            "READLUT",
            lambda d: d.read_lut(),
            packet(Opcode.READLUT),
            ack(Opcode.READLUT, GREY.tobytes()),
        ),
        (
            "CHECKSUM",
            lambda d: d.checksum(0, 0, 2, 2),
            packet(Opcode.CHECKSUM, bytes.fromhex("0000 0000 0002 0002")),
            ack(Opcode.CHECKSUM, struct.pack(">I", zlib.crc32(bytes(4)))),
        ),
    ],
)
def test_each_command_byte_by_byte(name: str, call: object, sent: bytes, answered: bytes) -> None:
    # The driver sends exactly these bytes and accepts the answer...
    transport = ScriptedTransport([(sent, answered)])
    call(Fb8Driver(transport))  # type: ignore[operator]
    assert transport.finished, name
    # ... and the simulated device answers exactly that to them (MOVABS
    # and LUT commands are checked on a device in its power-on state).
    _, answer = device_answer(sent)
    assert answer == answered, name


def test_pixels_runs_and_read_byte_by_byte() -> None:
    block = np.array([[9, 9, 9, 9], [1, 2, 3, 4]], dtype=np.uint8)
    runs = bytes.fromhex("0002 0004") + bytes((253, 9, 3, 1, 2, 3, 4))
    # Literal-heavy data goes as PIXELS, run-heavy as RUNS.
    flat = np.full((2, 4), 9, dtype=np.uint8)
    transport = ScriptedTransport(
        [
            (packet(Opcode.MOVABS, bytes.fromhex("0010 0020")), ack(Opcode.MOVABS)),
            (packet(Opcode.RUNS, bytes.fromhex("0002 0004 fd 09 fd 09")), ack(Opcode.RUNS)),
        ]
    )
    Fb8Driver(transport).write_rectangle(flat, 16, 32)
    assert transport.finished
    noisy = np.array([[1, 2, 3, 4]], dtype=np.uint8)
    transport = ScriptedTransport(
        [
            (packet(Opcode.MOVABS, bytes.fromhex("0000 0000")), ack(Opcode.MOVABS)),
            (packet(Opcode.PIXELS, bytes.fromhex("0001 0004 01 02 03 04")), ack(Opcode.PIXELS)),
        ]
    )
    Fb8Driver(transport).write_rectangle(noisy)
    assert transport.finished
    # The device executes both forms and READ returns the memory.
    device, answer = device_answer(
        packet(Opcode.MOVABS, bytes.fromhex("0010 0020")),
        packet(Opcode.RUNS, runs),
        packet(Opcode.READ, bytes.fromhex("0010 0020 0002 0004")),
    )
    assert answer == ack(Opcode.MOVABS) + ack(Opcode.RUNS) + ack(Opcode.READ, block.tobytes())
    assert np.array_equal(device.memory[32:34, 16:20], block)
    transport = ScriptedTransport(
        [
            (
                packet(Opcode.READ, bytes.fromhex("0010 0020 0002 0004")),
                ack(Opcode.READ, block.tobytes()),
            )
        ]
    )
    assert np.array_equal(Fb8Driver(transport).read_back(16, 32, 2, 4), block)


def test_device_refusals() -> None:
    bad_crc = bytearray(packet(Opcode.IDENT))
    bad_crc[-1] ^= 0xFF
    cases = [
        (bytes(bad_crc), nak(Opcode.IDENT, 1)),
        (packet(0x55), nak(0x55, 2)),
        (packet(Opcode.MOVABS, b"\x00"), nak(Opcode.MOVABS, 3)),
        (packet(Opcode.MOVABS, bytes.fromhex("0200 0000")), nak(Opcode.MOVABS, 4)),
        (packet(Opcode.READ, bytes.fromhex("0000 0000 0040 0200")), nak(Opcode.READ, 4)),
        (packet(Opcode.RUNS, bytes.fromhex("0001 0005 fd 09")), nak(Opcode.RUNS, 3)),
        (packet(Opcode.LUTBLK, b"\xff" + bytes(6)), nak(Opcode.LUTBLK, 4)),
    ]
    for sent, expected in cases:
        assert device_answer(sent)[1] == expected, sent.hex(" ")
    # Noise between packets is skipped.
    assert device_answer(b"\x00\xfe\n" + packet(Opcode.RESET))[1] == ack(Opcode.RESET)


def test_text_commands() -> None:
    _, answer = device_answer(b"id\r\n", b"STATUS\r", b"READ 3 4\r", b"READ x 4\r", b"FROB\n")
    assert answer.decode("ascii").split("\r\n") == [
        IDENTITY,
        "READY LOST=1 MASK=FF X=0 Y=0",
        "PIXEL 3 4 0 RGB 0 0 0",
        "ERR expected READ x y with whole numbers",
        "ERR unknown command 'FROB': expected ID, STATUS, RESET or READ x y",
        "",
    ]


def test_malformed_replies_are_retried_then_reported() -> None:
    good = ack(Opcode.IDENT, IDENTITY.encode())
    damaged = bytearray(good)
    damaged[10] ^= 0x20
    wrong_opcode = ack(Opcode.STATUS, bytes(6))
    busy = nak(Opcode.IDENT, 5)
    sent = packet(Opcode.IDENT)
    transport = ScriptedTransport(
        [(sent, bytes(damaged)), (sent, wrong_opcode), (sent, busy), (sent, None), (sent, good)]
    )
    driver = Fb8Driver(transport, resync_delay=0.0)
    assert driver.identify() == IDENTITY
    assert driver.resent == 4
    transport = ScriptedTransport([(sent, b"\x06\x10\xff\xff")] + [(sent, None)] * 5)
    with pytest.raises(DeviceError, match="no valid reply to IDENT after 6 tries"):
        Fb8Driver(transport, resync_delay=0.0).identify()
    transport = ScriptedTransport([(sent, nak(Opcode.IDENT, 2))])
    with pytest.raises(DeviceError, match=r"IDENT refused .UNKNOWN_OPCODE."):
        Fb8Driver(transport).identify()
    strange = b"\x41\x10\x00\x00" + struct.pack(">H", crc16(b"\x41\x10\x00\x00"))
    transport = ScriptedTransport([(sent, strange)] * 6)
    with pytest.raises(DeviceError, match="neither ACK nor NAK"):
        Fb8Driver(transport, resync_delay=0.0).identify()
