"""`portray sim serve matrix3000 --camera-back 16mm --roll DIR`: the
animation back served on its pseudo-terminal, its magazine and frame
counter kept in DIR and found there again by the next simulator, and film
of one back refused on another."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import serial

if TYPE_CHECKING:
    from conftest import SimServe


def talk(port: serial.Serial, sent: bytes) -> bytes:
    port.write(sent)
    answer = port.read_until(b"\r")
    return bytes(answer)


def test_a_served_magazine_is_found_again(sim_serve: SimServe, tmp_path: Path) -> None:
    roll = tmp_path / "roll"
    served_16mm = ("matrix3000", "--camera-back", "16mm", "--roll", str(roll), "--speed", "1000")
    with (
        sim_serve(*served_16mm) as served,
        serial.Serial(served.ports["matrix3000"], 9600, timeout=2) as port,
    ):
        for sent, answer in [
            (b"K\r", b"R K=A16 M=000 N=00000\r"),
            (b"LV16,400\r", b"R\r"),
            (b"A\r", b"RF=00002\r"),
            (b"A\r", b"RF=00003\r"),
        ]:
            assert talk(port, sent) == answer
    with (
        sim_serve(*served_16mm) as served,
        serial.Serial(served.ports["matrix3000"], 9600, timeout=2) as port,
    ):
        assert talk(port, b"K\r") == b"R K=A16 M=400 N=16000\r"
        assert talk(port, b"F\r") == b"RF=00003\r"
    # The 16 mm magazine is not the still back's film.
    refused = subprocess.run(
        [sys.executable, "-I", "-m", "portray", "sim", "serve", "matrix3000", "--roll", str(roll)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert refused.returncode == 1, refused.stderr
    assert refused.stderr.startswith("portray: error: ") and refused.stderr.count("\n") == 1
    assert "loaded on the 16 mm animation back, not the 35 mm still back" in refused.stderr
    assert "--camera-back 16mm" in refused.stderr
