"""The simulated Matrix Model 3000: the device side of
docs/protocols/matrix3000.md on a physical model (docs/film-simulation.md).
Its CRT shows the frame buffer's video signal; each exposure adds the
CRT's light, through the filter in the gate, to the latent image of the
frame in the camera back.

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
from pathlib import Path

import numpy as np

from devices.framebuffer import VideoSource
from devices.sim.faults import Faults
from recorder import protocol
from recorder.films import FILMS
from recorder.protocol import CHANNEL_LETTERS, Flags, Status
from recorder.sim import physics
from recorder.sim.roll import Roll

FILTER_CHANGE = 0.8
SHUTTER = 0.05
ADVANCE = 1.5
LOAD = 2.0
CRT_SETTLE = 0.3
CRT_GAMMA = 2.4
SPOT_SIGMA = (0.5, 0.6)  # the spot's spread, in lines and pixels
INTERRUPTED_SHARE = 0.4  # how much of an exposure cut short reaches the film
# The shapes of the commands with arguments (a line is upper case by then).
ONE_DIGIT = re.compile(r"[0-9]")
EXPOSURE_TIME = re.compile(r"[RGBN][0-9]{5}")
THREE_DIGITS = re.compile(r"[0-9]{3}")
FILM_LOAD = re.compile(r"[A-Z0-9]{3},[0-9]{2}")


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
    :meth:`Matrix3000Simulator.close_door`.
    """

    at: dict[int, str] = field(default_factory=dict)
    jam: float = 0.0
    sync_loss: float = 0.0
    door: float = 0.0


class Matrix3000Simulator:
    """The recorder. ``receive`` takes what arrives on its serial line;
    ``send`` is called with its replies."""

    def __init__(
        self,
        send: Callable[[bytes], None],
        video: VideoSource | None,
        store: Path | None = None,
        clock: SimClock | None = None,
        faults: Faults | None = None,
        camera_faults: CameraFaults | None = None,
    ) -> None:
        self.send_raw = send
        self.video_source = video
        self.store = store
        self.clock = clock or SimClock()
        self.faults = faults or Faults()
        self.camera_faults = camera_faults or CameraFaults()
        self.lock = threading.Lock()
        self.roll: Roll | None = Roll.open(store) if store is not None else None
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
        self.roll = Roll(film=film, length=frames, store=self.store)
        self.roll.save()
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
        return scheduled == kind or self.faults.happens(probability)

    # Commands.

    def _execute(self, text: str | None, scheduled: str | None) -> str:
        if self._camera_fault("door", scheduled):
            self.flags |= Flags.DOOR_OPEN
            if self.roll is not None:
                self.roll.fog()
        if text is None:
            return "E80"
        letter, argument = text[0], text[1:]
        if not argument and letter in "VSQFZXA":
            return self._simple_command(letter, scheduled)
        if letter == "M" and ONE_DIGIT.fullmatch(argument):
            return self._select_filter(int(argument), scheduled)
        if letter == "E" and EXPOSURE_TIME.fullmatch(argument):
            return self._set_exposure(argument[0], int(argument[1:]))
        if letter in ("B", "C") and THREE_DIGITS.fullmatch(argument):
            return self._set_crt(letter, int(argument))
        if letter == "L" and FILM_LOAD.fullmatch(argument):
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
            return f"RF={self._frame_number():03d}"
        if letter == "Z":
            return self._reset()
        if letter == "X":
            return self._expose(scheduled)
        return self._advance()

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

    def _load_command(self, code: str, frames: int) -> str:
        if code not in FILMS or frames < 1:
            return "E81"
        self.clock.sleep(LOAD)
        self._load(code, frames)
        return "R"

    def _film_problem(self) -> str | None:
        if self.roll is None:
            return "E20"
        if self.flags & Flags.DOOR_OPEN:
            return "E08"
        if self.flags & Flags.OUT_OF_FILM:
            return "E04"
        return None

    def _frame_number(self) -> int:
        return 0 if self.roll is None else self.roll.current + 1

    def status(self) -> Status:
        with self.lock:
            return self._status()

    def _status(self) -> Status:
        roll = self.roll
        flags = self.flags | (Flags.NO_FILM if roll is None else 0)
        if self.video_source is None:
            flags |= Flags.NO_SYNC  # nothing feeds the CRT
        if roll is not None and roll.frames[roll.current].fogged:
            flags |= Flags.FOGGED
        return Status(
            frame=self._frame_number(),
            left=0 if roll is None else roll.length - roll.current - 1,
            filter=self.filter,
            shutter_open=self.shutter_open,
            exposures="" if roll is None else roll.frames[roll.current].exposures,
            film="---" if roll is None else roll.film,
            brightness=self.brightness,
            contrast=self.contrast,
            flags=flags,
        )

    def _expose(self, scheduled: str | None) -> str:
        problem = self._film_problem()
        if problem:
            return problem
        assert self.roll is not None
        if self.video_source is None:
            return "E01"
        self._settle()
        channel = {1: "R", 2: "G", 3: "B", 4: "N"}.get(self.filter)
        seconds = self.exposure_ms[channel or "N"] / 1000
        self.clock.sleep(SHUTTER)
        self.shutter_open = True
        share = 1.0
        interrupted = self._camera_fault("sync_loss", scheduled)
        if interrupted:
            share = INTERRUPTED_SHARE
        self.clock.sleep(seconds * share)
        if channel is not None:
            exposure = self.exposure_of(self.video_source.video(), self.filter, seconds) * share
            self.roll.expose(exposure, channel if not interrupted else channel.lower())
        self.shutter_open = False
        self.clock.sleep(SHUTTER)
        return "E40" if interrupted else "R"

    def _advance(self) -> str:
        problem = self._film_problem()
        if problem:
            return problem
        assert self.roll is not None
        if self.roll.current + 1 >= self.roll.length:
            self.flags |= Flags.OUT_OF_FILM
            return "E04"
        self.clock.sleep(ADVANCE)
        self.roll.current += 1
        self.roll.save()
        return f"RF={self._frame_number():03d}"

    def _settle(self) -> None:
        """Waits until the CRT has shown the same picture for CRT_SETTLE."""
        frame_number = getattr(self.video_source, "frame_number", 0)
        if frame_number != self._video_frame:
            self._video_frame = frame_number
            self._video_changed = self.clock.now
        waited = self.clock.now - self._video_changed
        if waited < CRT_SETTLE:
            self.clock.sleep(CRT_SETTLE - waited)

    # Physics.

    def crt_light(self, video: np.ndarray) -> np.ndarray:
        """Relative light of the monochrome CRT (1 at full drive, default
        settings) for a video picture: the drive (mean of the three
        signals), contrast and brightness, the tube's gamma, and the spot."""
        drive = np.asarray(video, dtype=float).mean(axis=2) / 255.0
        signal = np.clip(
            drive * (self.contrast / 200.0) + (self.brightness - 128) / 1280.0, 0.0, 1.0
        )
        return _blur(np.power(signal, CRT_GAMMA), SPOT_SIGMA)

    def exposure_of(self, video: np.ndarray, position: int, seconds: float) -> np.ndarray:
        """The ``(3, h, w)`` exposure one shot adds to each layer."""
        light = self.crt_light(video)
        rates = physics.layer_response(position) * seconds * physics.reciprocity_factor(seconds)
        result: np.ndarray = rates[:, None, None] * light[None, :, :]
        return result


def flat_patch_densities(codes: np.ndarray, film: str = "K25") -> np.ndarray:
    """Layer densities ``(3, ...)`` of flat patches of code values ``(..., 3)``
    exposed as a shoot exposes them (each channel through its filter for
    the film's time, CRT at its default settings) and developed without
    grain: the recorder's response, for profiles and benchmarks."""
    exposure_ms = FILMS[film].exposure_ms
    light = np.power(np.asarray(codes, dtype=float) / 255.0, CRT_GAMMA)
    exposure = np.zeros((*light.shape[:-1], 3))
    for position, channel in ((1, "red"), (2, "green"), (3, "blue")):
        seconds = exposure_ms[channel] / 1000
        rates = physics.layer_response(position) * seconds * physics.reciprocity_factor(seconds)
        exposure += rates * light[..., position - 1, None]
    log_h = np.log10(np.maximum(exposure, 1e-12) / physics.REFERENCE_EXPOSURE)
    return np.stack([physics.density_of(log_h[..., layer], layer) for layer in range(3)])


def _blur(image: np.ndarray, sigmas: tuple[float, float]) -> np.ndarray:
    out = image
    for axis, sigma in enumerate(sigmas):
        radius = max(1, math.ceil(3 * sigma))
        offsets = np.arange(-radius, radius + 1)
        kernel = np.exp(-0.5 * (offsets / sigma) ** 2)
        kernel /= kernel.sum()
        padded = np.pad(
            out, [(radius, radius) if a == axis else (0, 0) for a in range(2)], mode="edge"
        )
        size = out.shape[axis]
        out = sum(
            weight * np.take(padded, np.arange(i, i + size), axis=axis)
            for i, weight in enumerate(kernel)
        )
    result: np.ndarray = np.asarray(out)
    return result
