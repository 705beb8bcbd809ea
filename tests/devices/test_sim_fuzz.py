"""Every simulator survives any byte stream and keeps answering as its
protocol says. Seeded streams of five classes (random bytes, mutated valid
commands, truncated commands, bursts of 1-8 KB mixing both, text lines
with stray bytes), each delivered in pieces split at random points, go to
each simulator; after each stream the documented resynchronisation and a
round trip (IDENT / IDENTIFY / V, then STATUS / S) must give exactly the
documented answer. Then the same through the pseudo-terminals, from a
pyserial client, with the serving threads checked alive."""

from __future__ import annotations

import random
import struct
import time
from collections import Counter
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from devices.comtal import protocol as comtal
from devices.comtal.protocol import Code, Mode
from devices.fb8 import protocol as fb8
from devices.fb8.protocol import ACK, Opcode
from devices.matrix3000 import protocol as matrix
from devices.serial_transport import SerialTransport
from devices.sim.comtal import ComtalLine, ComtalPtyServer, ComtalSimulator
from devices.sim.fb8 import Fb8Simulator, PtyServer
from devices.sim.matrix3000 import Matrix3000Simulator
from devices.sim.pty import PtyLink
from devices.transport import Transport

CLASSES = ("random", "mutated", "truncated", "burst", "text")
STREAMS_PER_SIMULATOR = 300


class FakeClock:
    """Time that passes only when the test says so."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


# Valid commands of each protocol, with random arguments.


def fb8_command(chooser: random.Random) -> bytes:
    opcode = chooser.choice(list(Opcode))
    sizes = {
        Opcode.MOVABS: 4,
        Opcode.WRMASK: 1,
        Opcode.FLOOD: 1,
        Opcode.LUT8: 4,
        Opcode.LUTRMP: 8,
        Opcode.READ: 8,
        Opcode.CHECKSUM: 8,
    }
    if opcode in (Opcode.PIXELS, Opcode.RUNS):
        rows, columns = chooser.randint(0, 20), chooser.randint(0, 40)
        data = bytes(chooser.randrange(256) for _ in range(rows * columns))
        if opcode == Opcode.RUNS:
            from devices.packbits import encode_rows

            data = encode_rows(data, max(columns, 1))
        payload = struct.pack(">HH", rows, columns) + data
    elif opcode == Opcode.LUTBLK:
        count = chooser.randint(0, 40)
        payload = bytes((chooser.randrange(256),)) + chooser.randbytes(3 * count)
    elif opcode in (Opcode.READ, Opcode.CHECKSUM):
        payload = struct.pack(
            ">HHHH", *(chooser.choice((0, 1, 63, 64, 511, 512, 600)) for _ in range(4))
        )
    else:
        payload = chooser.randbytes(sizes.get(opcode, 0))
    pick = chooser.random()
    if pick < 0.1:  # an opcode the protocol does not have, or any at all
        return fb8.packet(chooser.randrange(256), chooser.randbytes(chooser.randint(0, 9)))
    if pick < 0.2:  # a known opcode with a payload of the wrong length
        return fb8.packet(opcode, payload + chooser.randbytes(chooser.randint(1, 3)))
    if pick < 0.6:
        return fb8.packet(opcode, payload)
    words = chooser.choice(("ID", "STATUS", "RESET", "READ 3 4", "READ 600 1", "read x", "FROB"))
    return words.encode() + chooser.choice((b"\r", b"\n", b"\r\n"))


def comtal_command(chooser: random.Random) -> bytes:
    code, mode = chooser.choice(comtal.COMMANDS)
    word = int(mode) | chooser.choice((0, 0x0800, 0x1000, 0x1800, 0x0100, 0x0300, 0x0042))
    size = chooser.choice((0, 6, 8, 512, chooser.randint(0, 3000)))
    if code == Code.WRITE and mode == Mode.RECTANGLE and chooser.random() < 0.7:
        x, y = chooser.randint(0, 511), chooser.randint(0, 511)
        width, height = chooser.randint(1, 40), chooser.randint(1, 40)
        return comtal.message(code, word, comtal.rectangle_words(x, y, width, height))
    return comtal.message(code, word, chooser.randbytes(size))


def matrix_command(chooser: random.Random) -> bytes:
    text = chooser.choice(
        [
            "V",
            "S",
            "F",
            "Q",
            "Z",
            "X",
            "A",
            f"M{chooser.randint(0, 9)}",
            f"E{chooser.choice('RGBNX')}{chooser.randint(0, 99999):05d}",
            f"B{chooser.randint(0, 999):03d}",
            f"C{chooser.randint(0, 999):03d}",
            f"L{chooser.choice(('K25', 'XYZ', 'k25'))},{chooser.randint(0, 99):02d}",
            "FROB",
            " s ",
            "",
        ]
    )
    return text.encode() + chooser.choice((b"\r", b"\r\n", b"\n\r"))


# Streams.


def mutated(chooser: random.Random, data: bytes) -> bytes:
    out = bytearray(data)
    for _ in range(chooser.randint(1, 4)):
        action = chooser.randrange(5)
        at = chooser.randrange(len(out) + 1)
        if action == 0 and out:
            out[min(at, len(out) - 1)] ^= 1 << chooser.randrange(8)
        elif action == 1 and out:
            out[min(at, len(out) - 1)] = chooser.randrange(256)
        elif action == 2:
            out.insert(at, chooser.randrange(256))
        elif action == 3 and out:
            del out[min(at, len(out) - 1)]
        else:
            out[at:at] = out[at : at + chooser.randint(1, 8)]
    return bytes(out)


def text_noise(chooser: random.Random) -> bytes:
    """Lines that begin with a letter and hold stray, non-ASCII or far too
    many bytes, or end in the middle of a packet."""
    line = bytearray(chooser.choice(b"QIDSRqzXMLE"))
    for _ in range(chooser.choice((1, 5, 79, 80, 81, 200))):
        line.append(chooser.choice((chooser.randrange(0x20, 0x7F), chooser.randrange(256))))
    return bytes(line) + chooser.choice((b"\r", b"\n", b"", b"\x01\x10"))


def stream(chooser: random.Random, kind: str, command: Callable[[random.Random], bytes]) -> bytes:
    if kind == "random":
        return chooser.randbytes(chooser.randint(1, 8192))
    if kind == "mutated":
        return b"".join(mutated(chooser, command(chooser)) for _ in range(chooser.randint(1, 20)))
    if kind == "truncated":
        whole = command(chooser)
        return whole[: chooser.randrange(max(len(whole), 1))]
    if kind == "text":
        return b"".join(text_noise(chooser) for _ in range(chooser.randint(1, 10)))
    target = chooser.randint(1024, 8192)
    parts = bytearray()
    while len(parts) < target:
        pick = chooser.random()
        if pick < 0.4:
            parts += chooser.randbytes(chooser.randint(1, 512))
        elif pick < 0.7:
            parts += mutated(chooser, command(chooser))
        else:
            parts += command(chooser)
    return bytes(parts[:target])


def pieces(chooser: random.Random, data: bytes) -> Iterator[bytes]:
    """``data`` split at random points."""
    count = max(0, min(len(data) - 1, chooser.randint(0, 6)))
    cuts = sorted(chooser.sample(range(1, len(data)), count))
    for start, end in zip([0, *cuts], [*cuts, len(data)], strict=True):
        yield data[start:end]


def deliver(
    chooser: random.Random, data: bytes, receive: Callable[[bytes, float], None], clock: FakeClock
) -> None:
    """The pieces with gaps between them, mostly shorter than the
    inter-byte timeout, sometimes longer."""
    for piece in pieces(chooser, data):
        receive(piece, clock.now)
        clock.now += chooser.choice((0.0, 0.001, 0.02, 0.049, 0.2))


def cases(seed: int) -> Iterator[tuple[random.Random, str]]:
    chooser = random.Random(seed)
    for index in range(STREAMS_PER_SIMULATOR):
        yield chooser, CLASSES[index % len(CLASSES)]


# The three simulators, in-process.


def fb8_round_trip(device: Fb8Simulator, out: bytearray, clock: FakeClock) -> None:
    """Resynchronised as the protocol says (50 ms of silence, then CR),
    IDENT, STATUS and the text ID answer exactly."""
    clock.now += 0.06
    device.receive(b"\r", clock.now)
    out.clear()
    device.receive(fb8.packet(Opcode.IDENT), clock.now)
    assert bytes(out) == fb8.reply(ACK, Opcode.IDENT, fb8.IDENTITY.encode())
    out.clear()
    device.receive(fb8.packet(Opcode.STATUS), clock.now)
    flags = int(device.lost)
    status = struct.pack(">BBHH", flags, device.mask, device.x, device.y)
    assert bytes(out) == fb8.reply(ACK, Opcode.STATUS, status)
    out.clear()
    device.receive(b"ID\r", clock.now)
    assert bytes(out) == fb8.IDENTITY.encode() + b"\r\n"


def test_fb8_survives_any_stream() -> None:
    out = bytearray()
    clock = FakeClock()
    device = Fb8Simulator(out.extend, clock=clock)
    seen: Counter[str] = Counter()
    for chooser, kind in cases(8):
        deliver(chooser, stream(chooser, kind, fb8_command), device.receive, clock)
        fb8_round_trip(device, out, clock)
        seen[kind] += 1
    assert seen == dict.fromkeys(CLASSES, STREAMS_PER_SIMULATOR // len(CLASSES))


def comtal_round_trip(device: ComtalSimulator, clock: FakeClock) -> None:
    clock.now += 0.06  # a message incomplete after 50 ms is abandoned
    device.replies.clear()
    device.receive(comtal.message(Code.READ, Mode.IDENTIFY), clock.now)
    assert list(device.replies) == [
        comtal.reply(comtal.Status.OK, Code.READ, Mode.IDENTIFY, comtal.IDENTITY.encode())
    ]
    device.replies.clear()
    device.receive(comtal.message(Code.READ, Mode.STATUS), clock.now)
    status = struct.pack("<8h", int(device.lost), 512, 512, 4, *device.route, 0)
    assert list(device.replies) == [comtal.reply(comtal.Status.OK, Code.READ, Mode.STATUS, status)]
    device.replies.clear()


def test_comtal_survives_any_stream() -> None:
    clock = FakeClock()
    device = ComtalSimulator(clock=clock)
    seen: Counter[str] = Counter()
    for chooser, kind in cases(20):
        deliver(chooser, stream(chooser, kind, comtal_command), device.receive, clock)
        comtal_round_trip(device, clock)
        seen[kind] += 1
    assert seen == dict.fromkeys(CLASSES, STREAMS_PER_SIMULATOR // len(CLASSES))


class FlatVideo:
    frame_number = 1

    def video(self) -> np.ndarray:
        return np.full((512, 512, 3), 200, dtype=np.uint8)


def matrix_round_trip(device: Matrix3000Simulator, out: bytearray) -> None:
    """Resynchronised as the protocol says (ETX CR, answered E80 whatever
    the recorder held), then V and S answer exactly."""
    out.clear()
    device.receive(matrix.RESYNC)
    assert bytes(out) == b"E80\r"
    out.clear()
    device.receive(b"V\r")
    assert bytes(out) == b"R" + matrix.IDENTITY.encode() + b"\r"
    out.clear()
    device.receive(b"S\r")
    assert bytes(out) == matrix.status_line(device.status()).encode() + b"\r"
    out.clear()


@pytest.mark.parametrize("video", [None, FlatVideo()], ids=["no video", "video"])
def test_matrix3000_survives_any_stream(video: FlatVideo | None) -> None:
    out = bytearray()
    device = Matrix3000Simulator(out.extend, video)
    clock = FakeClock()
    seen: Counter[str] = Counter()
    # With a picture to expose, fewer streams: each X computes an exposure.
    for index, (chooser, kind) in enumerate(cases(3000)):
        if video is not None and index >= 100:
            break
        deliver(chooser, stream(chooser, kind, matrix_command), device.receive, clock)
        matrix_round_trip(device, out)
        seen[kind] += 1
    assert sum(seen.values()) == (STREAMS_PER_SIMULATOR if video is None else 100)


# Through the pseudo-terminals, from a serial client.


def drain(line: Transport, quiet: float = 0.08) -> None:
    """Reads until the simulator has been quiet for ``quiet`` seconds."""
    deadline = time.monotonic() + 5
    last = time.monotonic()
    while time.monotonic() - last < quiet and time.monotonic() < deadline:
        if line._read_some(65536, time.monotonic() + 0.02):
            last = time.monotonic()


def send_in_pieces(chooser: random.Random, line: Transport, data: bytes) -> None:
    for piece in pieces(chooser, data):
        line.write(piece)
        if chooser.random() < 0.3:
            time.sleep(chooser.choice((0.001, 0.01)))


def assert_serving(link: PtyLink) -> None:
    assert link.alive, "a serving thread died"
    assert link.failures == [], link.failures


def fb8_pty_round_trip(line: Transport) -> None:
    time.sleep(0.06)
    line.write(b"\r")
    drain(line)
    line.write(fb8.packet(Opcode.IDENT))
    expected = fb8.reply(ACK, Opcode.IDENT, fb8.IDENTITY.encode())
    assert line.read_exact(len(expected), 2.0) == expected
    line.write(b"ID\r")
    assert line.read_until(b"\r\n", timeout=2.0) == fb8.IDENTITY.encode() + b"\r\n"


def test_fb8_on_its_pty_survives_the_reported_streams() -> None:
    """The three bytes that killed it, then 30 bursts of 1-8 KB of garbage,
    then streams of every class split at random points."""
    chooser = random.Random(30)
    with PtyServer() as server, SerialTransport(server.port, 115200, timeout=2.0) as line:
        line.write(b"Q\xe9\r")
        assert line.read_until(b"\r\n", timeout=2.0).startswith(b"ERR ")
        fb8_pty_round_trip(line)
        for _ in range(30):
            line.write(chooser.randbytes(chooser.randint(1024, 8192)))
            fb8_pty_round_trip(line)
        for index in range(25):
            send_in_pieces(chooser, line, stream(chooser, CLASSES[index % 5], fb8_command))
            fb8_pty_round_trip(line)
        assert_serving(server)


def test_fb8_with_pacing_reassembles_a_packet_that_comes_in_pieces() -> None:
    """--baud pacing: 10 bytes, then the other 4,096; then random splits.
    Bytes sent while earlier ones are still on the wire are no gap."""
    chooser = random.Random(4100)
    pixels = bytes(range(256)) * 16
    packet = fb8.packet(Opcode.PIXELS, struct.pack(">HH", 64, 64) + pixels)
    accepted = fb8.reply(ACK, Opcode.PIXELS)
    with (
        PtyServer(baudrate=115200) as server,
        SerialTransport(server.port, 115200, timeout=3.0) as line,
    ):
        for cuts in ([10], *[sorted(chooser.sample(range(1, len(packet)), 3)) for _ in range(4)]):
            for start, end in zip([0, *cuts], [*cuts, len(packet)], strict=True):
                line.write(packet[start:end])
                time.sleep(0.002)
            assert line.read_exact(len(accepted), 3.0) == accepted
        # A real gap of more than 50 ms in the middle abandons the packet.
        line.write(packet[:100])
        time.sleep(0.15)
        line.write(packet[100:])
        time.sleep(0.5)
        drain(line)
        line.write(fb8.packet(Opcode.READ, fb8.region(0, 0, 1, 64)))
        expected = fb8.reply(ACK, Opcode.READ, pixels[:64])
        assert line.read_exact(len(expected), 3.0) == expected
        assert_serving(server)


def test_comtal_on_its_pty_survives_streams() -> None:
    chooser = random.Random(21)
    with ComtalPtyServer() as server, SerialTransport(server.port, 115200, timeout=2.0) as line:
        assert isinstance(server.device, ComtalLine)
        for index in range(40):
            send_in_pieces(chooser, line, stream(chooser, CLASSES[index % 5], comtal_command))
            time.sleep(0.06)
            drain(line)
            line.write(comtal.message(Code.READ, Mode.IDENTIFY))
            expected = comtal.reply(
                comtal.Status.OK, Code.READ, Mode.IDENTIFY, comtal.IDENTITY.encode()
            )
            assert line.read_exact(len(expected), 2.0) == expected
        assert_serving(server)


def test_matrix3000_on_its_pty_survives_streams() -> None:
    chooser = random.Random(22)
    link = PtyLink(lambda send: Matrix3000Simulator(send, None))
    with link, SerialTransport(link.port, 9600, timeout=2.0) as line:
        for index in range(40):
            send_in_pieces(chooser, line, stream(chooser, CLASSES[index % 5], matrix_command))
            drain(line)
            line.write(matrix.RESYNC)
            assert line.read_until(b"\r", timeout=2.0) == b"E80\r"
            line.write(b"V\r")
            assert line.read_until(b"\r", timeout=2.0) == b"R" + matrix.IDENTITY.encode() + b"\r"
        assert_serving(link)


def test_a_resynchronisation_damaged_by_one_bit_never_acts_on_film() -> None:
    """ETX CR with any one bit flipped, after any partial command the
    recorder may hold, carries out nothing that acts on film."""
    for held in (b"", b"X", b"A", b"x", b"M1", b"ER0", b"S"):
        for position in range(2):
            for bit in range(8):
                damaged = bytearray(matrix.RESYNC)
                damaged[position] ^= 1 << bit
                out = bytearray()
                device = Matrix3000Simulator(out.extend, FlatVideo())
                device.receive(b"LK25,36\rM1\r")
                before = device.status()
                device.receive(held)
                device.receive(bytes(damaged))
                device.receive(b"S\r")
                after = device.status()
                assert (after.frame, after.exposures) == (before.frame, before.exposures), (
                    held,
                    bytes(damaged),
                )
