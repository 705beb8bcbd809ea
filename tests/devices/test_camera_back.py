"""The animation camera backs of the Matrix 3000 as exact dialogues, both
sides: K, magazines, the 5-digit frame counter, single-frame advance
moving the counter by exactly one, the end of a magazine, the faults of
the film transport (a claw that slips, a double pull-down), and the still
back's dialogues unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from devices.errors import DeviceError, ProtocolError
from devices.film_recorder import FilmSkipped
from devices.matrix3000 import Matrix3000
from devices.matrix3000.protocol import (
    BACKS,
    BackReport,
    back_line,
    camera_back,
    parse_back,
    parse_status,
    status_line,
)
from devices.scripted import ScriptedTransport
from devices.sim.matrix3000 import CameraFaults, Matrix3000Simulator


class FlatVideo:
    frame_number = 1

    def video(self) -> np.ndarray:
        return np.full((64, 64, 3), 255, dtype=np.uint8)


def answers(
    back: str, *lines: str, faults: CameraFaults | None = None
) -> tuple[Matrix3000Simulator, list[str]]:
    out = bytearray()
    device = Matrix3000Simulator(out.extend, FlatVideo(), camera_faults=faults, back=BACKS[back])
    for line in lines:
        device.receive(line.encode("ascii") + b"\r")
    return device, out.decode("ascii").split("\r")[:-1]


def line(text: str) -> bytes:
    return text.encode("ascii") + b"\r"


def test_the_backs_and_their_magazines() -> None:
    assert [(b.code, b.frames_per_foot, b.digits) for b in BACKS.values()] == [
        ("S35", None, 3),
        ("A16", 40, 5),
        ("A35", 16, 5),
    ]
    # 16 mm: 40 frames a foot; 35 mm 4-perf: 16 (docs/protocols/matrix3000.md).
    assert [camera_back("16mm").frames(feet) for feet in (100, 400)] == [4000, 16000]
    assert [camera_back("35mm").frames(feet) for feet in (100, 400)] == [1600, 6400]
    with pytest.raises(ValueError, match="takes no magazines"):
        camera_back("still").frames(100)


def test_k_lines_round_trip() -> None:
    report = BackReport(BACKS["16mm"], 400, 16000)
    assert back_line(report) == "R K=A16 M=400 N=16000"
    assert parse_back("R K=A16 M=400 N=16000") == report
    for bad in ("R K=A17 M=100 N=04000", "R K=A16 M=100 N=4000", "RK=A16"):
        with pytest.raises(ProtocolError, match="not a camera back reply"):
            parse_back(bad)


def test_five_digit_status_lines_round_trip() -> None:
    text = "R F=12345 L=03655 W=2 H=0 E=RG T=V16 B=128 C=200 X=00"
    status = parse_status(text)
    assert (status.frame, status.left, status.digits) == (12345, 3655, 5)
    assert status_line(status) == text
    # The two counters have one width.
    with pytest.raises(ProtocolError):
        parse_status("R F=12345 L=036 W=2 H=0 E=RG T=V16 B=128 C=200 X=00")


def test_each_back_answers_k_and_loads_its_film_only() -> None:
    _, replies = answers("16mm", "K", "LV16,400", "K", "S", "F")
    assert replies == [
        "R K=A16 M=000 N=00000",
        "R",
        "R K=A16 M=400 N=16000",
        "R F=00001 L=15999 W=0 H=0 E=- T=V16 B=128 C=200 X=00",
        "RF=00001",
    ]
    _, replies = answers("35mm", "LV16,100", "LK25,100", "LV35,036", "LV35,36", "LV35,100", "K")
    assert replies == ["E81", "E81", "E81", "E80", "R", "R K=A35 M=100 N=01600"]
    _, replies = answers("still", "K", "LV16,36", "LV16,100", "LK25,36", "K")
    assert replies == ["R K=S35 M=000 N=00000", "E81", "E80", "R", "R K=S35 M=000 N=00036"]


def test_the_still_back_dialogue_is_as_it_was() -> None:
    _, replies = answers("still", "LK25,02", "S", "A", "F", "A", "S")
    assert replies == [
        "R",
        "R F=001 L=001 W=0 H=0 E=- T=K25 B=128 C=200 X=00",
        "RF=002",
        "RF=002",
        "E04",
        "R F=002 L=000 W=0 H=0 E=- T=K25 B=128 C=200 X=04",
    ]


def test_a_single_frame_advance_moves_the_counter_by_one_and_takes_its_time() -> None:
    device, replies = answers("16mm", "LV16,100", "A", "A", "A", "F")
    assert replies == ["R", "RF=00002", "RF=00003", "RF=00004", "RF=00004"]
    # 2 s to load, 0.5 s each pin-registered advance.
    assert device.clock.now == pytest.approx(2.0 + 3 * 0.5)


def test_the_end_of_a_magazine() -> None:
    """100 ft of 35 mm: 1,600 frames. The last is exposed like any other;
    A from it answers E04 and sets flag 04; X and A answer E04 until a
    fresh magazine is loaded."""
    device, replies = answers("35mm", "LV35,100", *["A"] * 1599, "S", "M1", "X", "S", "A")
    assert replies[1599] == "RF=01600"
    assert replies[1600] == "R F=01600 L=00000 W=0 H=0 E=- T=V35 B=128 C=200 X=00"
    assert replies[1601:] == [
        "R",
        "R",
        "R F=01600 L=00000 W=1 H=0 E=R T=V35 B=128 C=200 X=00",
        "E04",
    ]
    out = bytearray()
    device.send_raw = out.extend
    for command in ("S", "X", "A", "LV35,400", "S"):
        device.receive(line(command))
    assert out.decode().split("\r")[:-1] == [
        "R F=01600 L=00000 W=1 H=0 E=R T=V35 B=128 C=200 X=04",
        "E04",
        "E04",
        "R",
        "R F=00001 L=06399 W=1 H=0 E=- T=V35 B=128 C=200 X=00",
    ]


def test_the_film_transport_faults() -> None:
    # A claw that slips: the film stays and A says where.
    _, replies = answers("16mm", "LV16,100", "A", "F", faults=CameraFaults(at={2: "slip"}))
    assert replies == ["R", "RF=00001", "RF=00001"]
    # A double pull-down: two frames on, the one between unexposed.
    _, replies = answers("16mm", "LV16,100", "A", "F", faults=CameraFaults(at={2: "double"}))
    assert replies == ["R", "RF=00003", "RF=00003"]
    # Not past the end of the magazine: only one frame there.
    near_the_end = CameraFaults(at={1600: "double"})
    _, replies = answers("35mm", "LV35,100", *["A"] * 1598, "A", faults=near_the_end)
    assert replies[-2:] == ["RF=01599", "RF=01600"]


def test_the_driver_reads_the_back_and_loads_a_magazine() -> None:
    transport = ScriptedTransport(
        [(line("K"), line("R K=A16 M=100 N=04000")), (line("LV16,400"), line("R"))]
    )
    recorder = Matrix3000(transport)
    assert recorder.camera_back() == BackReport(BACKS["16mm"], 100, 4000)
    recorder.load_magazine("V16", 400)
    assert transport.finished
    # A reply of another shape (a late one to an earlier command) is no answer.
    transport = ScriptedTransport([(line("K"), line("R"))])
    with pytest.raises(DeviceError, match=r"no valid reply to K after 1 tries .*wrong shape 'R'"):
        Matrix3000(transport, retries=0).camera_back()


FRAME_1 = "R F=00001 L=03999 W=0 H=0 E=- T=V16 B=128 C=200 X=00"
FRAME_2 = "R F=00002 L=03998 W=0 H=0 E=- T=V16 B=128 C=200 X=00"
FRAME_3 = "R F=00003 L=03997 W=0 H=0 E=- T=V16 B=128 C=200 X=00"


def test_the_driver_checks_that_an_advance_moved_exactly_one_frame() -> None:
    # One frame on: done.
    transport = ScriptedTransport(
        [(line("S"), line(FRAME_1)), (line("A"), line("RF=00002")), (line("S"), line(FRAME_2))]
    )
    assert Matrix3000(transport).advance() == 2
    assert transport.finished
    # The claw slipped: the counter stayed, so A once more.
    transport = ScriptedTransport(
        [
            (line("S"), line(FRAME_1)),
            (line("A"), line("RF=00001")),
            (line("S"), line(FRAME_1)),
            (line("A"), line("RF=00002")),
            (line("S"), line(FRAME_2)),
        ]
    )
    assert Matrix3000(transport).advance() == 2
    assert transport.finished
    # Two frames on: the frame left blank is said, and where the film is.
    transport = ScriptedTransport(
        [(line("S"), line(FRAME_1)), (line("A"), line("RF=00003")), (line("S"), line(FRAME_3))]
    )
    with pytest.raises(FilmSkipped, match="jumped from 1 to 3") as skipped:
        Matrix3000(transport).advance()
    assert skipped.value.frame == 3


def test_the_film_transport_faults_come_with_the_line_s_too() -> None:
    """``portray sim serve matrix3000 --faults slip=...,double=...``."""
    from devices.sim.faults import Faults

    out = bytearray()
    device = Matrix3000Simulator(
        out.extend, None, faults=Faults.parse("slip=1,seed=3"), back=BACKS["16mm"]
    )
    for command in ("LV16,100", "A", "A"):
        device.receive(line(command))
    assert out.decode().split("\r")[:-1] == ["R", "RF=00001", "RF=00001"]
    out.clear()
    device.faults = Faults.parse("double=1")
    device.receive(line("A"))
    assert out == bytearray(b"RF=00003\r")
