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
CRT_SETTLE = 0.3
CRT_GAMMA = 2.4
SPOT_SIGMA = (0.5, 0.6)  # the spot's spread, in lines and pixels
INTERRUPTED_SHARE = 0.4  # how much of an exposure cut short reaches the film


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

    def receive(self, data: bytes) -> None:
        data = self.faults.line(data)
        for byte in data:
            if byte == 0x0D:
                text = bytes(self._line).decode("ascii", "replace").strip()
                self._line.clear()
                if text:
                    self._command(text)
            elif byte != 0x0A and len(self._line) < 80:
                self._line.append(byte)

    def _command(self, text: str) -> None:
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

    def _execute(self, text: str, scheduled: str | None) -> str:
        if self._camera_fault("door", scheduled):
            self.flags |= Flags.DOOR_OPEN
            if self.roll is not None:
                self.roll.fog()
        letter, argument = text[0].upper(), text[1:].upper()
        if letter == "V" and not argument:
            return "R" + protocol.IDENTITY
        if letter == "S" and not argument:
            return protocol.status_line(self._status())
        if letter == "Q" and not argument:
            return "R " + " ".join(f"{k}={v:05d}" for k, v in self.exposure_ms.items())
        if letter == "F" and not argument:
            return f"RF={self._frame_number():03d}"
        if letter == "Z" and not argument:
            self.clock.sleep(FILTER_CHANGE * abs(self.filter))
            self.filter, self.shutter_open = 0, False
            self.flags &= ~(Flags.FILTER_JAMMED | Flags.NO_SYNC)
            return "R"
        if letter == "M" and argument in ("0", "1", "2", "3", "4"):
            if self.flags & Flags.FILTER_JAMMED:
                return "E10"
            if self._camera_fault("jam", scheduled):
                self.flags |= Flags.FILTER_JAMMED
                return "E10"
            target = int(argument)
            self.clock.sleep(FILTER_CHANGE * abs(target - self.filter))
            self.filter = target
            return "R"
        if (
            letter == "E"
            and len(argument) == 6
            and argument[0] in "RGBN"
            and argument[1:].isdigit()
        ):
            value = int(argument[1:])
            if not 1 <= value <= 99999:
                return "E81"
            self.exposure_ms[argument[0]] = value
            return "R"
        if letter in "BC" and len(argument) == 3 and argument.isdigit():
            value = int(argument)
            if value > 255:
                return "E81"
            if letter == "B":
                self.brightness = value
            else:
                self.contrast = value
            return "R"
        if letter == "L" and "," in argument:
            code, _, count = argument.partition(",")
            if code not in FILMS or not count.isdigit() or not 1 <= int(count) <= 99:
                return "E81"
            self.clock.sleep(2.0)
            self._load(code, int(count))
            return "R"
        if letter == "X" and not argument:
            return self._expose(scheduled)
        if letter == "A" and not argument:
            return self._advance()
        return "E80"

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
