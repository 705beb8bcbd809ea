"""The Matrix 3000 protocol as exact dialogues, both sides, and the
driver's care with commands that act on film."""

from __future__ import annotations

import numpy as np
import pytest

from devices.errors import DeviceError
from devices.film_recorder import ExposureInterrupted, RecorderError, UnexpectedExposure
from devices.matrix3000 import Matrix3000
from devices.matrix3000.protocol import IDENTITY, RESYNC, Status, parse_status, status_line
from devices.scripted import ScriptedTransport
from devices.sim.matrix3000 import CameraFaults, Matrix3000Simulator


class FlatVideo:
    frame_number = 1

    def video(self) -> np.ndarray:
        return np.full((512, 512, 3), 255, dtype=np.uint8)


def answers(
    *lines: str, faults: CameraFaults | None = None
) -> tuple[Matrix3000Simulator, list[str]]:
    out = bytearray()
    device = Matrix3000Simulator(out.extend, FlatVideo(), camera_faults=faults)
    for line in lines:
        device.receive(line.encode("ascii") + b"\r")
    return device, out.decode("ascii").split("\r")[:-1]


FRESH = "R F=001 L=035 W=0 H=0 E=- T=K25 B=128 C=200 X=00"


def test_status_lines_round_trip() -> None:
    status = parse_status("R F=012 L=024 W=3 H=0 E=RGb T=K25 B=100 C=210 X=41")
    assert status == Status(12, 24, 3, False, "RGb", "K25", 100, 210, 0x41)
    assert status.completed == ["R", "G"] and status.interrupted
    assert status_line(status) == "R F=012 L=024 W=3 H=0 E=RGb T=K25 B=100 C=210 X=41"
    with pytest.raises(DeviceError, match="not a status reply"):
        parse_status("R F=12")


@pytest.mark.parametrize(
    ("call", "sent", "reply", "result"),
    [
        (lambda m: m.identify(), "V", "RMATRIX 3000 V1.2", IDENTITY),
        (lambda m: m.status().frame, "S", FRESH, 1),
        (lambda m: m.frame_counter(), "F", "RF=001", 1),
        (lambda m: m._state_command("M2"), "M2", "R", "R"),
        (lambda m: m._state_command("ER01606"), "ER01606", "R", "R"),
        (
            lambda m: m.exposures(),
            "Q",
            "R R=01000 G=01000 B=01000 N=01000",
            {"red": 1000, "green": 1000, "blue": 1000, "neutral": 1000},
        ),
        (lambda m: m.load_film("K25", 36), "LK25,36", "R", None),
        (lambda m: m.reset(), "Z", "R", None),
    ],
)
def test_each_state_command(call: object, sent: str, reply: str, result: object) -> None:
    transport = ScriptedTransport([(sent.encode() + b"\r", reply.encode() + b"\r")])
    assert call(Matrix3000(transport)) == result  # type: ignore[operator]
    assert transport.finished
    # The simulated recorder, with film loaded, answers exactly that.
    _, replies = answers("LK25,36", sent)
    assert replies == ["R", reply]


def line(text: str) -> bytes:
    return text.encode("ascii") + b"\r"


RED_DONE = "R F=001 L=035 W=1 H=0 E=R T=K25 B=128 C=200 X=00"
MOVED = "R F=002 L=034 W=0 H=0 E=- T=K25 B=128 C=200 X=00"
TIMES = "R R=01606 G=01000 B=01000 N=01000"


def test_crt_settings_and_film_commands() -> None:
    transport = ScriptedTransport([(b"B128\r", b"R\r"), (b"C200\r", b"R\r")])
    Matrix3000(transport).set_crt(128, 200)
    assert transport.finished
    # The wheel's position and the exposure time are read back.
    wheel = "R F=001 L=035 W=2 H=0 E=- T=K25 B=128 C=200 X=00"
    transport = ScriptedTransport([(line("M2"), line("R")), (line("S"), line(wheel))])
    Matrix3000(transport).select_filter("green")
    assert transport.finished
    transport = ScriptedTransport([(line("ER01606"), line("R")), (line("Q"), line(TIMES))])
    Matrix3000(transport).set_exposure("red", 1606)
    assert transport.finished
    # EXPOSE and ADVANCE are bracketed by status reads.
    transport = ScriptedTransport(
        [(line("S"), line(FRESH)), (line("X"), line("R")), (line("S"), line(RED_DONE))]
    )
    Matrix3000(transport).expose("R", 1.0)
    assert transport.finished
    transport = ScriptedTransport(
        [(line("S"), line(FRESH)), (line("A"), line("RF=002")), (line("S"), line(MOVED))]
    )
    assert Matrix3000(transport).advance() == 2
    device, replies = answers("LK25,02", "M1", "X", "S", "A", "A", "S")
    assert replies == [
        "R",
        "R",
        "R",
        "R F=001 L=001 W=1 H=0 E=R T=K25 B=128 C=200 X=00",
        "RF=002",
        "E04",
        "R F=002 L=000 W=1 H=0 E=- T=K25 B=128 C=200 X=04",
    ]
    assert device.clock.now > 0.8 + 1.0 + 1.5, "filter, exposure and advance took their time"


def test_refusals() -> None:
    _, replies = answers("X", "A", "FROB", "E R1", "ER00000", "B300", "LXYZ,10", "M7", "M12")
    assert replies == ["E20", "E20", "E80", "E80", "E81", "E81", "E81", "E81", "E80"]
    _, replies = answers("LK25,36", "M1", faults=CameraFaults(at={2: "jam"}))
    assert replies == ["R", "E10"]
    _, replies = answers("LK25,36", "M1", "X", "S", faults=CameraFaults(at={3: "sync_loss"}))
    assert replies[2] == "E40" and "E=r " in replies[3]
    device, replies = answers("LK25,36", "M1", "X", "S", faults=CameraFaults(at={2: "door"}))
    assert replies[2] == "E08" and replies[3].endswith("X=48")
    device.close_door()
    assert device.status().flags == 0x40
    transport = ScriptedTransport([(b"M1\r", b"E10\r")])
    with pytest.raises(RecorderError, match=r"filter wheel jammed .E10."):
        Matrix3000(transport).select_filter("red")


def test_state_commands_are_resent_but_film_commands_are_checked() -> None:
    # A garbled reply to a state command: the line resynchronised, sent again.
    transport = ScriptedTransport(
        [(b"V\r", b"?\x99\r"), (RESYNC, b"E80\r"), (b"V\r", b"RMATRIX 3000 V1.2\r")]
    )
    assert Matrix3000(transport, reply_timeout=0.05, action_time_scale=0).identify() == IDENTITY
    # E80 to a command the driver formed well: damage on the line, the same.
    transport = ScriptedTransport([(b"S\r", b"E80\r"), (RESYNC, b"E80\r"), (b"S\r", line(FRESH))])
    assert Matrix3000(transport, reply_timeout=0.05, action_time_scale=0).status().frame == 1

    def driver(dialogue: list[tuple[bytes, bytes | None]]) -> Matrix3000:
        return Matrix3000(ScriptedTransport(dialogue), reply_timeout=0.05, action_time_scale=0)

    # EXPOSE whose reply is lost, but the status shows the exposure: not re-sent.
    recorder = driver(
        [
            (line("S"), line(FRESH)),
            (line("X"), None),
            (RESYNC, b"E80\r"),
            (line("S"), line(RED_DONE)),
        ]
    )
    recorder.expose("R", 0.0)
    assert recorder.transport.finished  # type: ignore[attr-defined]
    # EXPOSE that never reached the film (lost, or garbled into Z): sent once more.
    recorder = driver(
        [
            (line("S"), line(FRESH)),
            (line("X"), line("R")),
            (line("S"), line(FRESH)),
            (line("X"), line("R")),
            (line("S"), line(RED_DONE)),
        ]
    )
    recorder.expose("R", 0.0)
    assert recorder.transport.finished  # type: ignore[attr-defined]
    # An exposure cut short shows in lower case: the frame is spoiled.
    cut = "R F=001 L=035 W=1 H=0 E=r T=K25 B=128 C=200 X=00"
    recorder = driver(
        [(line("S"), line(FRESH)), (line("X"), b"\r"), (RESYNC, b"E80\r"), (line("S"), line(cut))]
    )
    with pytest.raises(ExposureInterrupted, match="interrupted"):
        recorder.expose("R", 0.0)
    # Light through the wrong filter (an M1 garbled into M3) is refused.
    wrong = "R F=001 L=035 W=3 H=0 E=B T=K25 B=128 C=200 X=00"
    recorder = driver([(line("S"), line(FRESH)), (line("X"), line("R")), (line("S"), line(wrong))])
    with pytest.raises(UnexpectedExposure, match="received 'B', not one R exposure"):
        recorder.expose("R", 0.0)
    # ADVANCE whose reply is lost but which moved the film: not re-sent.
    recorder = driver(
        [(line("S"), line(FRESH)), (line("A"), None), (RESYNC, b"E80\r"), (line("S"), line(MOVED))]
    )
    assert recorder.advance() == 2
    # A damaged frame reply is only a damaged reply: the status decides.
    recorder = driver(
        [
            (line("S"), line(FRESH)),
            (line("A"), line("RF=0O2")),
            (line("S"), line(MOVED)),
        ]
    )
    assert recorder.advance() == 2
    # A recorder that never answers.
    transport = ScriptedTransport([(b"S\r", None)] + [(RESYNC, None), (b"S\r", None)] * 4)
    with pytest.raises(DeviceError, match="no valid reply to S after 5 tries"):
        Matrix3000(transport, reply_timeout=0.02, action_time_scale=0).status()
