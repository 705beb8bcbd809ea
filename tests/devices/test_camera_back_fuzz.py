"""The simulator fitted with an animation back survives any byte stream,
as tests/devices/test_sim_fuzz.py shows of the still back: seeded streams
of random bytes, mutated and truncated commands (the animation backs' own
among them: K, magazines, advances to the end of a short one) and bursts,
delivered in pieces, with the film transport's faults injected; after each
stream the documented resynchronisation (ETX CR, answered E80), then V, S
and K answer exactly, and the frame counter never moved but by A."""

from __future__ import annotations

import random

import numpy as np
import pytest

from devices.matrix3000 import protocol
from devices.matrix3000.protocol import BACKS
from devices.sim.faults import Faults
from devices.sim.matrix3000 import CameraFaults, Matrix3000Simulator

STREAMS = 300


class FlatVideo:
    frame_number = 1

    def video(self) -> np.ndarray:
        return np.full((32, 32, 3), 200, dtype=np.uint8)


def command(chooser: random.Random) -> bytes:
    text = chooser.choice(
        [
            "V",
            "S",
            "F",
            "K",
            "Q",
            "Z",
            "X",
            "A",
            "A",
            "A",
            f"M{chooser.randint(0, 9)}",
            f"E{chooser.choice('RGBNX')}{chooser.randint(0, 99999):05d}",
            f"L{chooser.choice(('V16', 'V35', 'K25', 'v16', 'XYZ'))},"
            f"{chooser.choice(('100', '400', '050', '999', '36', '1000'))}",
            f"K{chooser.randint(0, 9)}",
            "FROB",
            " k ",
            "",
        ]
    )
    return text.encode() + chooser.choice((b"\r", b"\r\n", b"\n\r"))


def mutated(chooser: random.Random, data: bytes) -> bytes:
    out = bytearray(data)
    for _ in range(chooser.randint(1, 4)):
        at = chooser.randrange(len(out) + 1)
        action = chooser.randrange(3)
        if action == 0 and out:
            out[min(at, len(out) - 1)] ^= 1 << chooser.randrange(8)
        elif action == 1:
            out[at:at] = bytes([chooser.randrange(256)])
        elif out:
            del out[min(at, len(out) - 1)]
    return bytes(out)


def stream(chooser: random.Random, kind: str) -> bytes:
    if kind == "random":
        return chooser.randbytes(chooser.randint(1, 300))
    commands = b"".join(command(chooser) for _ in range(chooser.randint(1, 30)))
    if kind == "mutated":
        return mutated(chooser, commands)
    if kind == "truncated":
        return commands[: chooser.randrange(len(commands) + 1)]
    # A burst mixing everything.
    return b"".join(
        chooser.choice((commands, chooser.randbytes(chooser.randint(1, 200)), b"A\r" * 50))
        for _ in range(chooser.randint(2, 12))
    )


def deliver(chooser: random.Random, data: bytes, device: Matrix3000Simulator) -> None:
    cuts = sorted(chooser.sample(range(len(data) + 1), min(len(data), chooser.randint(0, 6))))
    for start, end in zip([0, *cuts], [*cuts, len(data)], strict=True):
        device.receive(data[start:end])


def round_trip(device: Matrix3000Simulator, out: bytearray) -> None:
    out.clear()
    device.receive(protocol.RESYNC)
    assert bytes(out) == b"E80\r"
    for sent, expected in (
        (b"V\r", "R" + protocol.IDENTITY),
        (b"S\r", protocol.status_line(device.status())),
        (b"K\r", protocol.back_line(device._back_report())),
    ):
        out.clear()
        device.receive(sent)
        assert bytes(out) == expected.encode() + b"\r", sent
    out.clear()


@pytest.mark.parametrize("back", ["16mm", "35mm"])
@pytest.mark.parametrize("video", [False, True], ids=["no video", "video"])
def test_an_animation_back_survives_any_stream(back: str, video: bool) -> None:
    chooser = random.Random(f"{back} {video}")
    out = bytearray()
    device = Matrix3000Simulator(
        out.extend,
        FlatVideo() if video else None,
        faults=Faults(seed=7),
        camera_faults=CameraFaults(slip=0.02, double=0.02, jam=0.01, sync_loss=0.01),
        back=BACKS[back],
    )
    kinds = ("random", "mutated", "truncated", "burst")
    for index in range(STREAMS):
        frame = device.status().frame
        data = stream(chooser, kinds[index % len(kinds)])
        deliver(chooser, data, device)
        round_trip(device, out)
        status = device.status()
        assert status.digits == 5 and status.film in ("---", *BACKS[back].films)
        gate = device.film.gate()
        if gate is not None:
            assert gate.length in [BACKS[back].frames(feet) for feet in (100, 400)]
            assert 1 <= status.frame <= gate.length and status.left == gate.length - status.frame
        # Without a load the counter only goes forward.
        if b"L" not in data.upper():
            assert status.frame >= frame
        device.close_door()
