"""Hostile frame buffers: seeded devices that lie in one or two ways
(another identity, writes acknowledged but not made, replies damaged with
their CRCs made good, stale replies, refusals, endless busy, a memory
always lost, garbage) in front of a true simulated device. A load either
fails with a clear message or the true device really shows the picture:
the driver never reports success falsely."""

from __future__ import annotations

import random
import struct
from collections.abc import Callable

import numpy as np

from devices.comtal import ComtalDriver
from devices.comtal import protocol as comtal
from devices.comtal.protocol import Code, Mode
from devices.errors import DeviceError
from devices.fb8 import Fb8Driver, protocol
from devices.fb8.protocol import ACK, NAK, Opcode
from devices.scripted import InProcessTransport
from devices.sim.comtal import ComtalSimulator
from devices.sim.fb8 import Fb8Simulator

DEVICES = 60
WRITES = (Opcode.PIXELS, Opcode.RUNS, Opcode.LUTBLK, Opcode.FLOOD, Opcode.RESET)


def resealed(reply: bytes) -> bytes:
    """A reply whose CRC is made to fit whatever its bytes now are."""
    return reply[:-2] + struct.pack(">H", protocol.crc16(reply[:-2]))


Lie = Callable[[random.Random, int, bytes, bytes], bytes | None]


def other_identity(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    if opcode != Opcode.IDENT:
        return reply
    name = chooser.choice((b"ACME VECTOR DISPLAY 2", b"PORTRAY FB8 512x512x8 LUT256 V2", b""))
    return protocol.reply(ACK, opcode, name)


def damaged_payload(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    if len(reply) <= 6:
        return reply
    damaged = bytearray(reply)
    damaged[chooser.randrange(4, len(reply) - 2)] ^= 1 << chooser.randrange(8)
    return resealed(bytes(damaged))


def refusal(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    return protocol.reply(NAK, opcode, bytes((chooser.choice((2, 3, 4, 7, 0)),)))


def busy(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    return protocol.reply(NAK, opcode, bytes((5,)))


def always_lost(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    if opcode != Opcode.STATUS:
        return reply
    return resealed(reply[:4] + bytes((reply[4] | 1,)) + reply[5:])


def garbage(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    return chooser.randbytes(chooser.randint(0, 40))


def silence(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> None:
    return None


def other_opcode(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    return resealed(reply[:1] + bytes((opcode ^ 0x01,)) + reply[2:])


def short_payload(chooser: random.Random, opcode: int, sent: bytes, reply: bytes) -> bytes:
    payload = reply[4:-2]
    return protocol.reply(reply[0], opcode, payload[: len(payload) // 2])


LIES: dict[str, Lie] = {
    "other identity": other_identity,
    "damaged payload": damaged_payload,
    "refusal": refusal,
    "busy": busy,
    "always lost": always_lost,
    "garbage": garbage,
    "silence": silence,
    "other opcode": other_opcode,
    "short payload": short_payload,
}


class HostileLine(InProcessTransport):
    """A true device behind a lying front: writes that the front swallows
    are acknowledged without reaching the device."""

    name = "hostile"

    def __init__(self, chooser: random.Random, lies: dict[str, float], swallow: float) -> None:
        super().__init__(timeout=0.01)
        self.chooser, self.lies, self.swallow = chooser, lies, swallow
        self.answers = bytearray()
        self.device = Fb8Simulator(self.answers.extend)
        self.stale = b""

    def _write(self, data: bytes) -> None:
        opcode = data[1]
        if opcode in WRITES and self.chooser.random() < self.swallow:
            self.pending += protocol.reply(ACK, opcode)
            return
        self.answers.clear()
        self.device.receive(data)
        reply: bytes | None = bytes(self.answers)
        for name, rate in self.lies.items():
            if reply is not None and self.chooser.random() < rate:
                reply = LIES[name](self.chooser, opcode, data, reply)
        if reply is not None:
            self.pending += reply


def hostile(seed: int) -> HostileLine:
    chooser = random.Random(seed)
    kinds = chooser.sample(sorted(LIES), chooser.randint(1, 2))
    lies = {kind: chooser.choice((0.05, 0.3, 1.0)) for kind in kinds}
    swallow = chooser.choice((0.0, 0.0, 0.1, 1.0))
    return HostileLine(chooser, lies, swallow)


EXPECTED = (
    "identifies itself as",
    "refused",
    "stayed busy",
    "not answering",
    "does not show",
    "another kind",
)


def test_hostile_devices_give_no_false_success() -> None:
    generator = np.random.default_rng(44)
    outcomes = {"loaded": 0, "refused": 0}
    for seed in range(DEVICES):
        line = hostile(seed)
        plane = generator.integers(0, 256, (24, 70)).astype(np.uint8)
        plane[:12] = 9
        table = generator.integers(0, 256, (256, 3)).astype(np.uint8)
        driver = Fb8Driver(line, retries=3, resync_delay=0.0, busy_wait=0.001, busy_limit=0.02)
        try:
            driver.load_indexed(plane, table, 5, 6)
        except DeviceError as error:
            message = str(error)
            assert any(text in message for text in EXPECTED), f"device {seed}: {message}"
            outcomes["refused"] += 1
            continue
        device = line.device
        assert np.array_equal(device.memory[6:30, 5:75], plane), f"device {seed}: false success"
        assert np.array_equal(device.lut, table), f"device {seed}: false success"
        assert not device.lost, f"device {seed}: false success"
        outcomes["loaded"] += 1
    # Some liars are harmless (a damaged ACK of a write is resent): both happen.
    assert outcomes["refused"] >= DEVICES // 2 and outcomes["loaded"] >= 3, outcomes


def test_a_device_of_another_kind_is_refused_before_anything_is_written() -> None:
    line = HostileLine(random.Random(0), {"other identity": 1.0}, 0.0)
    driver = Fb8Driver(line)
    before = line.device.frame_number
    try:
        driver.load_indexed(np.ones((4, 4), np.uint8), np.zeros((256, 3), np.uint8))
    except DeviceError as error:
        assert "identifies itself as" in str(error) and "nothing was sent" in str(error)
    else:
        raise AssertionError("a device of another kind was loaded")
    assert line.device.frame_number == before, "nothing was written to it"


# The same for the Comtal.

COMTAL_WRITES = {(Code.WRITE, Mode.PIXELS), (Code.CONTROL, Mode.CLEAR), (Code.CONTROL, Mode.RESET)}


def comtal_resealed(header: bytes, data: bytes) -> bytes:
    status, code, mode, _, _, _ = comtal.REPLY.unpack(header)
    return comtal.reply(status, code, mode, data)


def comtal_lie(chooser: random.Random, kind: str, reply: bytes) -> bytes | None:
    if len(reply) < 16:  # garbage already: nothing left to lie about
        return None if kind == "silence" else reply
    header, data = reply[:16], reply[16:]
    status, code, mode, _, _, _ = comtal.REPLY.unpack(header)
    if kind == "other identity" and (code, mode) == (Code.READ, Mode.IDENTIFY):
        return comtal.reply(status, code, mode, b"ACME VECTOR DISPLAY 2")
    if kind == "damaged data" and data:
        damaged = bytearray(data)
        damaged[chooser.randrange(len(damaged))] ^= 1 << chooser.randrange(8)
        return comtal_resealed(header, bytes(damaged))
    if kind == "refusal":
        return comtal.reply(chooser.choice((2, 3, 4, 9)), code, mode)
    if kind == "busy":
        return comtal.reply(5, code, mode)
    if kind == "always lost" and (code, mode) == (Code.READ, Mode.STATUS):
        return comtal_resealed(header, bytes((data[0] | 1,)) + data[1:])
    if kind == "garbage":
        return chooser.randbytes(chooser.randint(0, 40))
    if kind == "silence":
        return None
    if kind == "other command":
        return comtal.reply(status, code, mode ^ 0x0800, data)
    return reply


COMTAL_LIES = (
    "other identity",
    "damaged data",
    "refusal",
    "busy",
    "always lost",
    "garbage",
    "silence",
    "other command",
)


class HostileComtal(InProcessTransport):
    name = "hostile"

    def __init__(self, chooser: random.Random, lies: dict[str, float], swallow: float) -> None:
        super().__init__(timeout=0.01)
        self.chooser, self.lies, self.swallow = chooser, lies, swallow
        self.device = ComtalSimulator()

    def _write(self, data: bytes) -> None:
        code, mode = struct.unpack_from("<HH", data)
        if (code, mode & 0xE000) in COMTAL_WRITES and self.chooser.random() < self.swallow:
            self.pending += comtal.reply(0, code, mode)
            return
        self.device.receive(data)
        while self.device.replies:
            reply: bytes | None = self.device.replies.popleft()
            for kind, rate in self.lies.items():
                if reply is not None and self.chooser.random() < rate:
                    reply = comtal_lie(self.chooser, kind, reply)
            if reply is not None:
                self.pending += reply


def test_hostile_comtals_give_no_false_success() -> None:
    generator = np.random.default_rng(45)
    outcomes = {"loaded": 0, "refused": 0}
    for seed in range(40):
        chooser = random.Random(seed)
        kinds = chooser.sample(COMTAL_LIES, chooser.randint(1, 2))
        lies = {kind: chooser.choice((0.05, 0.3, 1.0)) for kind in kinds}
        line = HostileComtal(chooser, lies, chooser.choice((0.0, 0.0, 0.1, 1.0)))
        plane = generator.integers(0, 256, (512, 512)).astype(np.uint8)
        driver = ComtalDriver(line, retries=3, resync_delay=0.0, reconnect_timeout=0.0)
        try:
            driver.show_grey(plane)
        except DeviceError as error:
            assert any(text in str(error) for text in EXPECTED), f"device {seed}: {error}"
            outcomes["refused"] += 1
            continue
        video = line.device.video()
        assert all(np.array_equal(video[..., gun], plane) for gun in range(3)), f"device {seed}"
        assert not line.device.lost, f"device {seed}: false success"
        outcomes["loaded"] += 1
    assert outcomes["refused"] >= 20 and outcomes["loaded"] >= 3, outcomes
