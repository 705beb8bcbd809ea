"""The animation camera backs' examples in docs/protocols/matrix3000.md
(blocks marked ``camera-back 16mm`` or ``camera-back 35mm``, with ``video``
when the CRT shows a picture) replayed against the simulator fitted with
that back, byte for byte, as tests/devices/test_protocol_docs.py replays
the still back's."""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from devices.matrix3000.protocol import BACKS
from devices.sim.matrix3000 import Matrix3000Simulator

DOCUMENT = Path(__file__).resolve().parents[2] / "docs" / "protocols" / "matrix3000.md"
BLOCK = re.compile(r"^```camera-back ([^\n]*)\n(.*?)^```", re.MULTILINE | re.DOTALL)


@dataclass
class Example:
    line: int
    back: str
    video: bool
    steps: list[tuple[bytes, bytes]] = field(default_factory=list)

    def __str__(self) -> str:
        return f"matrix3000.md:{self.line} ({self.back})"


def _bytes(text: str) -> bytes:
    value = ast.literal_eval(text.strip())
    assert isinstance(value, str), text
    return value.encode("latin-1")


def examples() -> list[Example]:
    text = DOCUMENT.read_text(encoding="utf-8")
    found = []
    for match in BLOCK.finditer(text):
        options = match[1].split()
        example = Example(text.count("\n", 0, match.start()) + 1, options[0], "video" in options)
        for raw in match[2].splitlines():
            word, _, rest = raw.partition(" ")
            if word == "send":
                example.steps.append((_bytes(rest), b""))
            elif word == "receive":
                sent, received = example.steps[-1]
                example.steps[-1] = (sent, received + _bytes(rest))
            else:
                assert word in ("", "#"), f"{example}: {raw!r}"
        found.append(example)
    return found


class FlatVideo:
    frame_number = 1

    def video(self) -> np.ndarray:
        return np.full((512, 512, 3), 128, dtype=np.uint8)


@pytest.mark.parametrize("example", examples(), ids=str)
def test_every_camera_back_example_is_what_the_simulator_does(example: Example) -> None:
    out = bytearray()
    device = Matrix3000Simulator(
        out.extend, FlatVideo() if example.video else None, back=BACKS[example.back]
    )
    for number, (sent, received) in enumerate(example.steps, 1):
        out.clear()
        device.receive(sent)
        assert bytes(out) == received, f"{example}, step {number}: sent {sent!r}"


def test_the_examples_show_both_animation_backs_and_their_commands() -> None:
    found = examples()
    assert {example.back for example in found} == {"16mm", "35mm"}
    sent = {data[:1] for example in found for data, _ in example.steps}
    assert {b"K", b"L", b"F", b"A", b"X", b"S", b"M", b"E"} <= sent
