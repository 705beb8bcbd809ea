"""The Matrix Model 3000 film recorder driver (docs/protocols/matrix3000.md).
It talks only through a :class:`~devices.transport.Transport` (a serial
line by default; a USB serial adapter is the same to it).

Commands that only set or report state are re-sent when their reply is
lost or damaged. EXPOSE and ADVANCE act on film and are never re-sent
blindly: after an uncertain reply the driver asks for the status and
reads there whether the exposure was made (or interrupted) or the film
advanced.
"""

from __future__ import annotations

import logging
import re

from devices.errors import DeviceError, Disconnected, ProtocolError, TransportTimeout
from devices.exchange import LINE_ERRORS, exchange_with_retries
from devices.film_recorder import (
    ExposureInterrupted,
    FilmSkipped,
    Recorder,
    RecorderError,
    UnexpectedExposure,
)
from devices.matrix3000 import protocol
from devices.matrix3000.protocol import CHANNEL_LETTERS, ERRORS, FILTERS, BackReport, Status
from devices.transport import Transport

log = logging.getLogger("devices.matrix3000")
FRAME_REPLY = re.compile(r"RF=(\d{3}|\d{5})")
TIMES_REPLY = re.compile(r"R R=\d{5} G=\d{5} B=\d{5} N=\d{5}")
IDENTITY_REPLY = re.compile(r"R\S.*")


class Matrix3000(Recorder):
    """A Matrix Model 3000 on ``transport``.

    Parameters
    ----------
    retries
        Re-sends of a state command whose reply is lost or damaged.
    reply_timeout
        Seconds allowed for a reply beyond the action's own duration.
    action_time_scale
        How much of an action's real duration to wait for (1 for a real
        recorder; a simulated one running faster than real time needs less).
    """

    def __init__(
        self,
        transport: Transport,
        retries: int = 4,
        reply_timeout: float = 2.0,
        action_time_scale: float = 1.0,
    ) -> None:
        self.transport = transport
        self.retries = retries
        self.reply_timeout = reply_timeout
        self.action_time_scale = action_time_scale
        self.steps: list[str] = []

    def _send(self, text: str, duration: float = 0.0) -> str:
        """One command and its reply line (without CR); raises on E."""
        self.transport.write(protocol.command(text))
        timeout = self.reply_timeout + duration * self.action_time_scale
        line = self.transport.read_until(b"\r", limit=200, timeout=timeout)
        try:
            reply = line[:-1].decode("ascii")
        except UnicodeDecodeError:
            raise ProtocolError(f"a reply that is not ASCII: {line!r}") from None
        reply = reply.lstrip("\0")
        if reply.startswith("E") and len(reply) >= 3:
            try:
                code = int(reply[1:3], 16)
            except ValueError:
                raise ProtocolError(f"a malformed error reply: {reply!r}") from None
            if code == 0x80:
                # The driver sends only well-formed commands: the line damaged it.
                raise ProtocolError(
                    f"matrix3000 {self.transport.name}: {text}: not understood (E80), "
                    "damaged on the line"
                )
            if code in ERRORS:
                kind = ExposureInterrupted if code == 0x40 else RecorderError
                raise kind(
                    f"matrix3000 {self.transport.name}: {text}: {ERRORS[code]} (E{code:02X})", code
                )
        if not reply.startswith("R"):
            raise ProtocolError(f"a reply that is neither R nor E: {reply!r}")
        return reply

    def _state_command(
        self, text: str, duration: float = 0.0, shape: re.Pattern[str] | None = None
    ) -> str:
        """``text``'s reply, sent again while it is lost or damaged; a reply
        with a result must have ``shape`` (a late reply to an earlier
        command, a plain ``R``, is not taken for it)."""

        def send() -> str:
            reply = self._send(text, duration)
            if shape is not None and shape.fullmatch(reply) is None:
                raise ProtocolError(
                    f"matrix3000 {self.transport.name}: {text}: a reply of the wrong shape "
                    f"{reply!r}"
                )
            return reply

        reply = exchange_with_retries(
            send,
            f"matrix3000 {self.transport.name}",
            text,
            self.retries,
            self._resynchronise,
            log,
            nobody="the recorder is not answering",
        )
        self._step(text, reply)
        return reply

    def _resynchronise(self) -> None:
        """Ends any partial line the recorder holds without carrying it out
        (ETX CR makes it malformed), and reads past the E80 that answers it,
        so that a late reply is not taken for the next one."""
        try:
            self.transport.discard_input()
            self.transport.write(protocol.RESYNC)
            self.transport.read_until(b"E80\r", limit=4096, timeout=self.reply_timeout)
        except (TransportTimeout, Disconnected) as error:
            log.info("matrix3000 %s: resynchronising: %s", self.transport.name, error)

    def _step(self, text: str, reply: str) -> None:
        self.steps.append(text)
        log.info("matrix3000 %s: %s -> %s", self.transport.name, text, reply)

    # State.

    def identify(self) -> str:
        return self._state_command("V", shape=IDENTITY_REPLY)[1:]

    def status(self) -> Status:
        return protocol.parse_status(self._state_command("S", shape=protocol.STATUS))

    def camera_back(self) -> BackReport:
        return protocol.parse_back(self._state_command("K", shape=protocol.BACK_REPLY))

    def reset(self) -> None:
        # The wheel may have to travel back from the clear position.
        self._state_command("Z", duration=4 * protocol.FILTER_CHANGE)

    def select_filter(self, name: str) -> None:
        """Moves the wheel and checks, in the status, that it got there."""
        if name not in FILTERS:
            raise ValueError(f"filter {name!r}: expected one of {', '.join(FILTERS)}")
        for _ in range(self.retries + 1):
            self._state_command(f"M{FILTERS[name]}", duration=4 * protocol.FILTER_CHANGE)
            position = self.status().filter
            if position == FILTERS[name]:
                return
            log.info(
                "matrix3000 %s: the wheel is at %d, not %s; again",
                self.transport.name,
                position,
                name,
            )
        raise DeviceError(
            f"matrix3000 {self.transport.name}: the filter wheel will not go to {name}"
        )

    def set_exposure(self, channel: str, milliseconds: int) -> None:
        if channel not in CHANNEL_LETTERS or not 1 <= milliseconds <= 99999:
            raise ValueError(
                f"exposure {channel} {milliseconds} ms: expected red, green, blue or neutral, "
                "1-99999 ms"
            )
        for _ in range(self.retries + 1):
            self._state_command(f"E{CHANNEL_LETTERS[channel]}{milliseconds:05d}")
            if self.exposures().get(channel) == milliseconds:
                return
        raise DeviceError(
            f"matrix3000 {self.transport.name}: the {channel} exposure will not read back as "
            f"{milliseconds} ms"
        )

    def exposures(self) -> dict[str, int]:
        reply = self._state_command("Q", shape=TIMES_REPLY)
        try:
            fields = dict(item.split("=") for item in reply[1:].split())
            letters = {letter: name for name, letter in CHANNEL_LETTERS.items()}
            return {letters[key]: int(value) for key, value in fields.items()}
        except (ValueError, KeyError):
            raise ProtocolError(
                f"matrix3000 {self.transport.name}: a malformed Q reply {reply!r}"
            ) from None

    def set_crt(self, brightness: int, contrast: int) -> None:
        for letter, value in (("B", brightness), ("C", contrast)):
            if not 0 <= value <= 255:
                raise ValueError(f"CRT {letter} {value}: expected 0-255")
            self._state_command(f"{letter}{value:03d}")

    def frame_counter(self) -> int:
        return self._frame_of(self._state_command("F", shape=FRAME_REPLY))

    def _frame_of(self, reply: str) -> int:
        match = FRAME_REPLY.fullmatch(reply)
        if match is None:
            raise ProtocolError(
                f"matrix3000 {self.transport.name}: a malformed frame reply {reply!r}"
            )
        return int(match.group(1))

    def load_film(self, code: str, frames: int) -> None:
        self._state_command(f"L{code},{frames:02d}", duration=protocol.LOAD)

    def load_magazine(self, code: str, feet: int) -> None:
        self._state_command(f"L{code},{feet:03d}", duration=protocol.LOAD)

    # Acting on film.

    def _send_film_command(self, text: str, duration: float) -> str:
        """Sends a command that acts on film once; a lost or damaged reply
        is not an error here (the caller reads the status to learn what
        happened), only refusals are."""
        try:
            return self._send(text, duration)
        except LINE_ERRORS as error:
            self._resynchronise()
            return f"(uncertain: {error})"

    def expose(self, letter: str, seconds_expected: float) -> None:
        """Exposes the frame in the gate once through the filter in place
        (channel ``letter``: R, G, B or N). The status before and after
        must differ by exactly this exposure: a command lost or garbled
        on the line (nothing new on the film) is sent once more; anything
        else on the film is an error that spoils the frame."""
        before = self.status()
        for _ in range(2):
            reply = self._send_film_command("X", seconds_expected + 1.5)
            after = self.status()
            if after.frame != before.frame or not after.exposures.startswith(before.exposures):
                raise UnexpectedExposure(
                    f"matrix3000 {self.transport.name}: frame {before.frame} with exposures "
                    f"{before.exposures or 'none'} became frame {after.frame} with "
                    f"{after.exposures or 'none'} during an exposure",
                    0,
                )
            new = after.exposures[len(before.exposures) :]
            if new == letter:
                self._step("X", reply)
                return
            if new == letter.lower():
                raise ExposureInterrupted(
                    f"matrix3000 {self.transport.name}: the exposure of frame {after.frame} "
                    "was interrupted",
                    0x40,
                )
            if new:
                raise UnexpectedExposure(
                    f"matrix3000 {self.transport.name}: frame {after.frame} received {new!r}, "
                    f"not one {letter} exposure",
                    0,
                )
            log.info(
                "matrix3000 %s: EXPOSE reached no film (%s); sending it again",
                self.transport.name,
                reply,
            )
        raise DeviceError(
            f"matrix3000 {self.transport.name}: EXPOSE twice, and no exposure reached frame "
            f"{before.frame}; the recorder is not exposing"
        )

    def advance(self) -> int:
        """Advances the film one frame; returns the new frame number. The
        frame counter before and after says whether it happened: one frame
        on is done, none is sent again (a command lost, or a claw that
        slipped), more is :class:`~devices.film_recorder.FilmSkipped`."""
        before = self.status()
        for _ in range(2):
            reply = self._send_film_command("A", 3.0)
            after = self.status()
            if after.frame == before.frame + 1:
                self._step("A", reply)
                return after.frame
            if after.frame > before.frame:
                self._step("A", reply)
                raise FilmSkipped(
                    f"matrix3000 {self.transport.name}: the frame counter jumped from "
                    f"{before.frame} to {after.frame}",
                    after.frame,
                )
            if after.frame != before.frame:
                raise DeviceError(
                    f"matrix3000 {self.transport.name}: the frame counter jumped from "
                    f"{before.frame} to {after.frame}"
                )
            log.info(
                "matrix3000 %s: ADVANCE did not move the film (%s); sending it again",
                self.transport.name,
                reply,
            )
        raise DeviceError(
            f"matrix3000 {self.transport.name}: ADVANCE twice, and the film stayed at frame "
            f"{before.frame}"
        )
