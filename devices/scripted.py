"""A transport that plays a written dialogue: each write must be exactly
the bytes expected next, and is answered with the bytes given. Protocol
tests use it to check a driver byte by byte, in the manner of pymeasure's
``expected_protocol``."""

from __future__ import annotations

import time
from collections.abc import Sequence

from devices.transport import Transport


class DialogueMismatch(AssertionError):
    """The driver sent something other than the dialogue's next message."""


class InProcessTransport(Transport):
    """A transport to something in this process that answers each write at
    once: its answers wait in ``pending`` until read (a read with nothing
    pending waits out its timeout). Subclasses say what a write does."""

    def __init__(self, timeout: float) -> None:
        super().__init__(timeout)
        self.pending = bytearray()

    def _read_some(self, limit: int, deadline: float) -> bytes:
        if not self.pending:
            time.sleep(max(0.0, min(0.01, deadline - time.monotonic())))
            return b""
        chunk = bytes(self.pending[:limit])
        del self.pending[:limit]
        return chunk

    def discard_input(self) -> None:
        self.pending.clear()

    def close(self) -> None:
        pass


class ScriptedTransport(InProcessTransport):
    """``ScriptedTransport([(sent, answered), ...])``; ``answered`` may be
    ``None`` for no answer (the read then times out)."""

    name = "scripted"

    def __init__(
        self, dialogue: Sequence[tuple[bytes, bytes | None]], timeout: float = 0.05
    ) -> None:
        super().__init__(timeout)
        self.dialogue = list(dialogue)
        self.step = 0

    def _write(self, data: bytes) -> None:
        if self.step >= len(self.dialogue):
            raise DialogueMismatch(
                f"step {self.step}: the dialogue is over, but {data.hex(' ')} was sent"
            )
        expected, answer = self.dialogue[self.step]
        if data != expected:
            raise DialogueMismatch(
                f"step {self.step}: expected {expected.hex(' ')}\n"
                f"                got {data.hex(' ')}"
            )
        self.step += 1
        if answer:
            self.pending += answer

    @property
    def finished(self) -> bool:
        return self.step == len(self.dialogue) and not self.pending
