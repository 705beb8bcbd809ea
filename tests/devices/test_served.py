"""`portray sim serve` for each simulator, reached from this process through
the pseudo-terminals it prints: plain pyserial speaking the documented
bytes, and the portray drivers as they would reach real devices."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest
import serial

from devices.comtal import ComtalDriver
from devices.comtal import protocol as comtal
from devices.fb8 import Fb8Driver
from devices.fb8 import protocol as fb8
from devices.matrix3000 import Matrix3000
from devices.matrix3000 import protocol as matrix
from devices.serial_transport import SerialTransport

if TYPE_CHECKING:
    from conftest import SimServe

COMMAND = [sys.executable, "-I", "-m", "portray", "sim", "serve"]


def line_of(port: serial.Serial, end: bytes) -> bytes:
    data = port.read_until(end)
    assert data.endswith(end), data
    return bytes(data)


def test_served_fb8_survives_the_three_bytes_and_answers(sim_serve: SimServe) -> None:
    with sim_serve("fb8") as served, serial.Serial(served.ports["fb8"], 38400, timeout=2) as port:
        port.write(b"Q\xe9\r")
        assert line_of(port, b"\r\n") == (
            b"ERR a text line holds only printable ASCII (bytes 20 to 7E)\r\n"
        )
        port.write(b"ID\r\n")
        assert line_of(port, b"\r\n") == fb8.IDENTITY.encode() + b"\r\n"
        port.write(fb8.packet(fb8.Opcode.STATUS))
        expected = fb8.reply(fb8.ACK, fb8.Opcode.STATUS, bytes.fromhex("01 ff 0000 0000"))
        assert port.read(len(expected)) == expected


def test_served_comtal_speaks_its_byte_stream(sim_serve: SimServe) -> None:
    with sim_serve("comtal") as served:
        with serial.Serial(served.ports["comtal"], timeout=2) as port:
            port.write(comtal.message(comtal.Code.READ, comtal.Mode.IDENTIFY))
            expected = comtal.reply(
                comtal.Status.OK, comtal.Code.READ, comtal.Mode.IDENTIFY, comtal.IDENTITY.encode()
            )
            assert port.read(len(expected)) == expected
        # The portray driver reaches it as it would a real one.
        plane = np.random.default_rng(3).integers(0, 256, (512, 512)).astype(np.uint8)
        with SerialTransport(served.ports["comtal"], timeout=2.0) as line:
            driver = ComtalDriver(line)
            driver.show_grey(plane)  # verified against the device's checksums
            assert driver.status().route == (0, 0, 0)
            assert np.array_equal(driver.read_plane(0, 100, 200, 64, 32), plane[200:232, 100:164])


def test_served_matrix3000_photographs_a_served_frame_buffer(
    tmp_path: Path, sim_serve: SimServe
) -> None:
    roll = tmp_path / "roll"
    arguments = ("matrix3000", "--framebuffer", "fb8", "--speed", "1e6", "--roll", str(roll))
    with sim_serve(*arguments) as served:
        assert list(served.ports) == ["fb8", "matrix3000"]
        with serial.Serial(served.ports["matrix3000"], 9600, timeout=2) as port:
            port.write(b"V\r")
            assert line_of(port, b"\r") == b"R" + matrix.IDENTITY.encode() + b"\r"
            port.write(b"S\r")
            assert line_of(port, b"\r") == b"R F=000 L=000 W=0 H=0 E=- T=--- B=128 C=200 X=20\r"
        with (
            SerialTransport(served.ports["fb8"], baudrate=38400, timeout=1.0) as fb8_line,
            SerialTransport(served.ports["matrix3000"], timeout=2.0) as recorder_line,
        ):
            plane = np.full((512, 512), 255, dtype=np.uint8)
            Fb8Driver(fb8_line).show_grey(plane)
            recorder = Matrix3000(recorder_line, action_time_scale=1e-6)
            recorder.load_film("K25", 3)
            recorder.select_filter("red")
            recorder.set_exposure("red", 100)
            recorder.expose("R", 0.1)
            assert recorder.advance() == 2
    # Served again on the same roll folder: the same film, one frame on.
    with (
        sim_serve("matrix3000", "--roll", str(roll)) as served,
        serial.Serial(served.ports["matrix3000"], 9600, timeout=2) as port,
    ):
        port.write(b"S\r")
        status = matrix.parse_status(line_of(port, b"\r")[:-1].decode())
    assert (status.frame, status.left, status.film) == (2, 1, "K25")
    assert status.flags == matrix.Flags.NO_SYNC, "no frame buffer served this time"


def test_served_matrix3000_without_video_refuses_to_expose(sim_serve: SimServe) -> None:
    with (
        sim_serve("matrix3000", "--speed", "100") as served,
        serial.Serial(served.ports["matrix3000"], 9600, timeout=2) as port,
    ):
        for sent, answer in [
            (b"LK25,36\r", b"R\r"),
            (b"X\r", b"E01\r"),
            (b"S\r", b"R F=001 L=035 W=0 H=0 E=- T=K25 B=128 C=200 X=01\r"),
        ]:
            port.write(sent)
            assert line_of(port, b"\r") == answer


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (("fb8", "--roll", "x"), "--framebuffer and --roll go with matrix3000"),
        (("comtal", "--framebuffer", "fb8"), "--framebuffer and --roll go with matrix3000"),
        (("fb8", "--speed", "3"), "--speed goes with matrix3000"),
        (("matrix3000", "--speed", "0"), "--speed must be a positive number"),
        (("matrix3000", "--speed", "nan"), "--speed must be a positive number"),
        (("comtal", "--baud", "9600"), "--baud paces the 8-bit frame buffer"),
        (("matrix3000", "--video", "v.png"), "--video saves a frame buffer's picture"),
        (("fb8", "--faults", "busy=2"), "--faults: fault busy: expected a probability"),
        (("fb8", "--faults", "frob=1"), "--faults: unknown fault 'frob'"),
    ],
)
def test_bad_options_get_one_line(arguments: tuple[str, ...], message: str) -> None:
    result = subprocess.run(
        [*COMMAND, *arguments], capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 1
    assert result.stderr.startswith(f"portray: error: {message}"), result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert result.stdout == ""


def test_a_status_packet_through_pyserial_is_byte_exact(sim_serve: SimServe) -> None:
    """The documented STATUS example, as another program would send it."""
    with (
        sim_serve("fb8", "--baud", "115200") as served,
        serial.Serial(served.ports["fb8"], 115200, timeout=2) as port,
    ):
        port.write(bytes.fromhex("01 11 00 00 B8 CF"))
        assert port.read(12) == bytes.fromhex("06 11 00 06 01 FF 00 00 00 00 94 71")
        # A packet written in two pieces, paced as on the line.
        packet = fb8.packet(fb8.Opcode.MOVABS, struct.pack(">HH", 3, 4))
        port.write(packet[:3])
        port.write(packet[3:])
        assert port.read(6) == fb8.reply(fb8.ACK, fb8.Opcode.MOVABS)
