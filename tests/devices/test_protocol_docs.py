"""Every example in docs/protocols/ replayed against its simulator, byte for
byte. Examples are fenced ``exchange`` blocks: ``send`` and ``receive``
lines in hexadecimal or quoted ASCII, ``pause`` for silence on the line;
each block starts with a device just switched on (for the Matrix 3000 the
block's info string may add ``video``: a picture on its CRT)."""

from __future__ import annotations

import ast
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from devices.comtal.protocol import COMMANDS, Code, Mode
from devices.fb8.protocol import Opcode, Refusal
from devices.sim.comtal import ComtalSimulator
from devices.sim.fb8 import Fb8Simulator
from devices.sim.matrix3000 import Matrix3000Simulator

DOCS = Path(__file__).resolve().parents[2] / "docs" / "protocols"
BLOCK = re.compile(r"^```exchange([^\n]*)\n(.*?)^```", re.MULTILINE | re.DOTALL)


@dataclass
class Step:
    sent: bytes = b""
    received: bytes = b""
    pause: float = 0.0


@dataclass
class Exchange:
    document: str
    line: int
    options: list[str]
    steps: list[Step] = field(default_factory=list)

    def __str__(self) -> str:
        return f"{self.document}:{self.line}"


def parse_bytes(text: str) -> bytes:
    text = text.strip()
    if text.startswith('"'):
        value = ast.literal_eval(text)
        assert isinstance(value, str), text
        return value.encode("latin-1")
    return bytes.fromhex(text)


def exchanges(name: str) -> list[Exchange]:
    document = (DOCS / name).read_text(encoding="utf-8")
    found = []
    for match in BLOCK.finditer(document):
        exchange = Exchange(name, document.count("\n", 0, match.start()) + 1, match[1].split())
        for raw in match[2].splitlines():
            word, _, rest = raw.partition(" ")
            if word == "send":
                exchange.steps.append(Step(sent=parse_bytes(rest)))
            elif word == "receive":
                assert exchange.steps and exchange.steps[-1].sent, f"{exchange}: receive first"
                exchange.steps[-1].received += parse_bytes(rest)
            elif word == "pause":
                exchange.steps.append(Step(pause=float(rest)))
            else:
                assert word in ("", "#"), f"{exchange}: {raw!r} is not send, receive or pause"
        found.append(exchange)
    return found


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def replay(exchange: Exchange, talk: Callable[[bytes, float], bytes], clock: Clock) -> None:
    for number, step in enumerate(exchange.steps, 1):
        clock.now += step.pause
        if step.sent:
            answer = talk(step.sent, clock.now)
            assert answer.hex(" ") == step.received.hex(" "), (
                f"{exchange}, step {number}: sent {step.sent!r}"
            )


def fb8_talker(clock: Clock) -> Callable[[bytes, float], bytes]:
    out = bytearray()
    device = Fb8Simulator(out.extend, clock=clock)

    def talk(data: bytes, now: float) -> bytes:
        out.clear()
        device.receive(data, now)
        return bytes(out)

    return talk


def comtal_talker(clock: Clock) -> Callable[[bytes, float], bytes]:
    device = ComtalSimulator(clock=clock)

    def talk(data: bytes, now: float) -> bytes:
        device.receive(data, now)
        answer = b"".join(device.replies)
        device.replies.clear()
        return answer

    return talk


class FlatVideo:
    frame_number = 1

    def video(self) -> np.ndarray:
        return np.full((512, 512, 3), 128, dtype=np.uint8)


def matrix_talker(clock: Clock, video: bool) -> Callable[[bytes, float], bytes]:
    out = bytearray()
    device = Matrix3000Simulator(out.extend, FlatVideo() if video else None)

    def talk(data: bytes, now: float) -> bytes:
        out.clear()
        device.receive(data, now)
        return bytes(out)

    return talk


def talker(exchange: Exchange, clock: Clock) -> Callable[[bytes, float], bytes]:
    if exchange.document == "fb8.md":
        return fb8_talker(clock)
    if exchange.document == "comtal.md":
        return comtal_talker(clock)
    return matrix_talker(clock, "video" in exchange.options)


ALL = [
    exchange for name in ("fb8.md", "comtal.md", "matrix3000.md") for exchange in exchanges(name)
]


@pytest.mark.parametrize("exchange", ALL, ids=str)
def test_every_example_is_what_the_simulator_does(exchange: Exchange) -> None:
    clock = Clock()
    replay(exchange, talker(exchange, clock), clock)


def sent(name: str) -> list[bytes]:
    return [step.sent for exchange in exchanges(name) for step in exchange.steps if step.sent]


def test_the_fb8_examples_show_every_opcode_and_refusal() -> None:
    packets = [data for data in sent("fb8.md") if data[:1] == b"\x01"]
    opcodes = {data[1] for data in packets}
    assert {int(op) for op in Opcode} - {Opcode.READLUT} <= opcodes
    answers = [step.received for ex in exchanges("fb8.md") for step in ex.steps]
    reasons = {answer[4] for answer in answers if answer[:1] == b"\x15"}
    assert {int(r) for r in Refusal} - {Refusal.BUSY} <= reasons
    assert any(data[:1].isalpha() for data in sent("fb8.md")), "text lines shown"


def test_the_comtal_examples_show_every_command() -> None:
    shown = {(data[0], (data[2] | data[3] << 8) & 0xE000) for data in sent("comtal.md")}
    expected = set(COMMANDS) - {(Code.READ, Mode.COLOR_MAP)}
    assert {(int(code), int(mode)) for code, mode in expected} <= shown


def test_the_matrix3000_examples_show_every_command_and_error() -> None:
    letters = {data.strip()[:1].upper() for data in sent("matrix3000.md")}
    assert set("VSFMEQBCLXAZ") <= {letter.decode() for letter in letters if letter}
    answers = b"".join(step.received for ex in exchanges("matrix3000.md") for step in ex.steps)
    for code in (b"E01", b"E04", b"E20", b"E80", b"E81"):
        assert code in answers, code


def test_the_comtal_python_recipe_runs() -> None:
    """The documented way for a program to reach the simulated Comtal
    in-process, run as written."""
    document = (DOCS / "comtal.md").read_text(encoding="utf-8")
    recipes = re.findall(r"^```python\n(.*?)^```", document, re.MULTILINE | re.DOTALL)
    assert len(recipes) == 1
    exec(compile(recipes[0], "comtal.md", "exec"), {})
