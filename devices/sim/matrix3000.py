"""The simulated Matrix Model 3000: the device side of
docs/protocols/matrix3000.md. Its CRT shows a frame buffer's video
signal; each exposure sends the CRT's picture, through the filter in the
gate, to the film in its camera back, a :class:`~devices.film_recorder.FilmBack`:
by default :class:`ProtocolFilm`, which keeps only what the status reports
(the physics of light on film is the recorder package's,
docs/film-simulation.md).

Time runs on a :class:`SimClock`: durations are real (seconds of exposure,
filter changes, film advance) and recorded, but tests run the clock as
fast as they like.
"""

from __future__ import annotations

import math
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from devices.film_recorder import FilmBack, Gate, Shot
from devices.framebuffer import VideoSource
from devices.matrix3000 import protocol
from devices.matrix3000.protocol import (
    CHANNEL_LETTERS,
    CRT_SETTLE,
    FILTER_CHANGE,
    LOAD,
    POSITION_LETTERS,
    SHUTTER,
    STILL_BACK,
    BackReport,
    CameraBack,
    Flags,
    Status,
)
from devices.sim.faults import Faults

INTERRUPTED_SHARE = 0.4  # how much of an exposure cut short reaches the film
# The shapes of the commands with arguments (a line is upper case by then).
ONE_DIGIT = re.compile(r"[0-9]")
EXPOSURE_TIME = re.compile(r"[RGBN][0-9]{5}")
THREE_DIGITS = re.compile(r"[0-9]{3}")
# L: a roll's frames on the still back, a magazine's feet on an animation back.
FILM_LOAD = re.compile(r"[A-Z0-9]{3},[0-9]{2}")
MAGAZINE_LOAD = re.compile(r"[A-Z0-9]{3},[0-9]{3}")


class SimClock:
    """Simulated time: :meth:`sleep` advances it and waits ``seconds /
    speed`` of real time (``speed`` infinite: no waiting)."""

    def __init__(self, speed: float = math.inf) -> None:
        self.speed = speed
        self.now = 0.0

    def sleep(self, seconds: float) -> None:
        self.now += seconds
        if math.isfinite(self.speed) and seconds > 0:
            time.sleep(seconds / self.speed)


@dataclass
class CameraFaults:
    """Faults of the camera back, each at the ``n``-th command received
    (counting from 1) or with a probability per command.

    ``jam``: the filter wheel jams at the next filter change (E10 until a
    reset). ``ignore``: the command is lost on the line (no action, no
    reply). ``lose_reply``: the command is carried out but its reply is
    lost. ``sync_loss``: video sync is lost during the next exposure, which
    is cut short (E40). ``door``: the camera door is opened: the
    frame in the gate is fogged and every film command answers E08 until
    :meth:`Matrix3000Simulator.close_door`. ``slip``: the next advance's
    claw misses the perforations: the film stays, and ``A`` answers the
    frame it stayed on. ``double``: the next advance pulls the film on two
    frames (one left unexposed), when the film has two more.
    """

    at: dict[int, str] = field(default_factory=dict)
    jam: float = 0.0
    sync_loss: float = 0.0
    door: float = 0.0
    slip: float = 0.0
    double: float = 0.0


class ProtocolFilm(FilmBack):
    """Film that keeps only what the recorder's status reports of each
    frame (its exposures, whether it was fogged), in memory: the film back
    of a simulator that only speaks the protocol."""

    def __init__(self) -> None:
        self.film: str | None = None  # the type loaded
        self.exposures: list[str] = []  # by frame
        self.fogged: list[bool] = []
        self.current = 0  # the index of the frame in the gate

    def knows(self, film: str) -> bool:
        return film in protocol.FILM_TYPES + protocol.MOTION_FILM_TYPES

    def load(self, film: str, frames: int) -> None:
        self.film, self.current = film, 0
        self.exposures, self.fogged = [""] * frames, [False] * frames

    def gate(self) -> Gate | None:
        if self.film is None:
            return None
        index = self.current
        return Gate(
            self.film, index + 1, len(self.exposures), self.exposures[index], self.fogged[index]
        )

    def expose(self, shot: Shot) -> None:
        self.exposures[self.current] += shot.letter

    def fog(self) -> None:
        self.fogged[self.current] = True

    def advance(self) -> None:
        self.current += 1


class Matrix3000Simulator:
    """The recorder. ``receive`` takes what arrives on its serial line;
    ``send`` is called with its replies; ``back`` is the camera back fitted
    (the still back by default) and ``film`` the film in it (default:
    :class:`ProtocolFilm`, no film loaded)."""

    def __init__(
        self,
        send: Callable[[bytes], None],
        video: VideoSource | None,
        film: FilmBack | None = None,
        clock: SimClock | None = None,
        faults: Faults | None = None,
        camera_faults: CameraFaults | None = None,
        *,
        back: CameraBack = STILL_BACK,
    ) -> None:
        self.send_raw = send
        self.back = back
        self.video_source = video
        self.film = film or ProtocolFilm()
        self.clock = clock or SimClock()
        self.faults = faults or Faults()
        self.camera_faults = camera_faults or CameraFaults()
        self.lock = threading.Lock()
        self.filter = 0
        self.shutter_open = False
        self.exposure_ms = dict.fromkeys(CHANNEL_LETTERS.values(), 1000)
        self.brightness, self.contrast = 128, 200
        self.flags = 0
        self.commands = 0
        self.pending_sync_loss = False
        self._line = bytearray()
        self._line_length = 0
        self._line_printable = True
        self._video_frame = -1
        self._video_changed = 0.0

    # The camera, by hand.

    def close_door(self) -> None:
        with self.lock:
            self.flags &= ~Flags.DOOR_OPEN

    def load(self, film: str, frames: int) -> None:
        with self.lock:
            self._load(film, frames)

    def _load(self, film: str, frames: int) -> None:
        self.film.load(film, frames)
        self.flags &= ~(Flags.NO_FILM | Flags.OUT_OF_FILM)

    # The line.

    def receive(self, data: bytes, arrived: float | None = None) -> None:
        """Bytes as they arrive on the serial line. Nothing on the line
        makes the recorder raise; a line without its CR waits, however long,
        for the CR (the protocol has no partial-line timeout)."""
        for byte in self.faults.line(data):
            if byte == 0x0D:
                self._end_line()
            elif byte != 0x0A:
                self._line_length += 1
                if not 0x20 <= byte <= 0x7E:
                    self._line_printable = False
                elif self._line_length <= protocol.LINE_LIMIT:
                    self._line.append(byte)

    def _end_line(self) -> None:
        well_formed = self._line_printable and self._line_length <= protocol.LINE_LIMIT
        text = self._line.decode("ascii").strip(" ").upper() if well_formed else None
        self._line.clear()
        self._line_length, self._line_printable = 0, True
        if text != "":  # an empty line is no command: it only ends what came before
            self._command(text)

    def _command(self, text: str | None) -> None:
        """Carries out one line (``None``: a line that breaks the rules of
        lines, answered E80) and answers it."""
        with self.lock:
            self.commands += 1
        faults = self.faults
        if faults.happens(faults.ignore_command):
            return
        scheduled = self.camera_faults.at.get(self.commands)
        if scheduled == "ignore":
            return
        with self.lock:
            reply = self._execute(text, scheduled)
        if faults.happens(faults.lose_reply) or scheduled == "lose_reply":
            return
        self.send_raw(reply.encode("ascii") + b"\r")

    def _camera_fault(self, kind: str, scheduled: str | None) -> bool:
        probability = getattr(self.camera_faults, kind)
        # The film transport's faults may also come with the line's (--faults).
        probability = max(probability, getattr(self.faults, kind, 0.0))
        return scheduled == kind or self.faults.happens(probability)

    # Commands.

    def _execute(self, text: str | None, scheduled: str | None) -> str:
        if self._camera_fault("door", scheduled):
            self.flags |= Flags.DOOR_OPEN
            if self.film.gate() is not None:
                self.film.fog()
        if text is None:
            return "E80"
        letter, argument = text[0], text[1:]
        if not argument and letter in "VSQFZXAK":
            return self._simple_command(letter, scheduled)
        if letter == "M" and ONE_DIGIT.fullmatch(argument):
            return self._select_filter(int(argument), scheduled)
        if letter == "E" and EXPOSURE_TIME.fullmatch(argument):
            return self._set_exposure(argument[0], int(argument[1:]))
        if letter in ("B", "C") and THREE_DIGITS.fullmatch(argument):
            return self._set_crt(letter, int(argument))
        shape = MAGAZINE_LOAD if self.back.animation else FILM_LOAD
        if letter == "L" and shape.fullmatch(argument):
            return self._load_command(argument[:3], int(argument[4:]))
        return "E80"

    def _simple_command(self, letter: str, scheduled: str | None) -> str:
        """The commands of one letter alone."""
        if letter == "V":
            return "R" + protocol.IDENTITY
        if letter == "S":
            return protocol.status_line(self._status())
        if letter == "Q":
            return "R " + " ".join(f"{k}={v:05d}" for k, v in self.exposure_ms.items())
        if letter == "F":
            return self._frame_reply()
        if letter == "K":
            return protocol.back_line(self._back_report())
        if letter == "Z":
            return self._reset()
        if letter == "X":
            return self._expose(scheduled)
        return self._advance(scheduled)

    def _reset(self) -> str:
        self.clock.sleep(FILTER_CHANGE * abs(self.filter))
        self.filter, self.shutter_open = 0, False
        self.flags &= ~(Flags.FILTER_JAMMED | Flags.NO_SYNC)
        return "R"

    def _select_filter(self, target: int, scheduled: str | None) -> str:
        if target > 4:
            return "E81"
        if self.flags & Flags.FILTER_JAMMED:
            return "E10"
        if self._camera_fault("jam", scheduled):
            self.flags |= Flags.FILTER_JAMMED
            return "E10"
        self.clock.sleep(FILTER_CHANGE * abs(target - self.filter))
        self.filter = target
        return "R"

    def _set_exposure(self, channel: str, milliseconds: int) -> str:
        if milliseconds < 1:
            return "E81"
        self.exposure_ms[channel] = milliseconds
        return "R"

    def _set_crt(self, letter: str, value: int) -> str:
        if value > 255:
            return "E81"
        if letter == "B":
            self.brightness = value
        else:
            self.contrast = value
        return "R"

    def _load_command(self, code: str, number: int) -> str:
        """``number``: a roll's frames (the still back) or a magazine's feet."""
        back = self.back
        if code not in back.films or not self.film.knows(code):
            return "E81"
        if back.animation and number not in back.magazines:
            return "E81"
        if not back.animation and number < 1:
            return "E81"
        self.clock.sleep(LOAD)
        self._load(code, back.frames(number) if back.animation else number)
        return "R"

    def _back_report(self) -> BackReport:
        gate = self.film.gate()
        frames = 0 if gate is None else gate.length
        feet = frames // self.back.frames_per_foot if self.back.frames_per_foot else 0
        return BackReport(self.back, feet, frames)

    def _frame_reply(self) -> str:
        return f"RF={self._frame_number():0{self.back.digits}d}"

    def _film_problem(self) -> str | None:
        if self.film.gate() is None:
            return "E20"
        if self.flags & Flags.DOOR_OPEN:
            return "E08"
        if self.flags & Flags.OUT_OF_FILM:
            return "E04"
        return None

    def _frame_number(self) -> int:
        gate = self.film.gate()
        return 0 if gate is None else gate.frame

    def status(self) -> Status:
        with self.lock:
            return self._status()

    def _status(self) -> Status:
        gate = self.film.gate()
        flags = self.flags | (Flags.NO_FILM if gate is None else 0)
        if self.video_source is None:
            flags |= Flags.NO_SYNC  # nothing feeds the CRT
        if gate is not None and gate.fogged:
            flags |= Flags.FOGGED
        return Status(
            frame=0 if gate is None else gate.frame,
            left=0 if gate is None else gate.length - gate.frame,
            filter=self.filter,
            shutter_open=self.shutter_open,
            exposures="" if gate is None else gate.exposures,
            film="---" if gate is None else gate.film,
            brightness=self.brightness,
            contrast=self.contrast,
            flags=flags,
            digits=self.back.digits,
        )

    def _expose(self, scheduled: str | None) -> str:
        problem = self._film_problem()
        if problem:
            return problem
        if self.video_source is None:
            return "E01"
        self._settle()
        channel = POSITION_LETTERS.get(self.filter)
        seconds = self.exposure_ms[channel or "N"] / 1000
        self.clock.sleep(SHUTTER)
        self.shutter_open = True
        share = 1.0
        interrupted = self._camera_fault("sync_loss", scheduled)
        if interrupted:
            share = INTERRUPTED_SHARE
        self.clock.sleep(seconds * share)
        if channel is not None:
            shot = Shot(
                self.video_source.video(),
                self.filter,
                seconds,
                self.brightness,
                self.contrast,
                share,
                channel if not interrupted else channel.lower(),
            )
            self.film.expose(shot)
        self.shutter_open = False
        self.clock.sleep(SHUTTER)
        return "E40" if interrupted else "R"

    def _advance(self, scheduled: str | None) -> str:
        problem = self._film_problem()
        if problem:
            return problem
        gate = self.film.gate()
        assert gate is not None
        if gate.frame >= gate.length:
            self.flags |= Flags.OUT_OF_FILM
            return "E04"
        self.clock.sleep(self.back.advance)
        if self._camera_fault("slip", scheduled):
            return self._frame_reply()
        self.film.advance()
        if self._camera_fault("double", scheduled) and gate.frame + 1 < gate.length:
            self.clock.sleep(self.back.advance)
            self.film.advance()
        return self._frame_reply()

    def _settle(self) -> None:
        """Waits until the CRT has shown the same picture for CRT_SETTLE."""
        frame_number = getattr(self.video_source, "frame_number", 0)
        if frame_number != self._video_frame:
            self._video_frame = frame_number
            self._video_changed = self.clock.now
        waited = self.clock.now - self._video_changed
        if waited < CRT_SETTLE:
            self.clock.sleep(CRT_SETTLE - waited)
