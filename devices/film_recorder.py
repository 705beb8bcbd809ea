"""What a film recorder driver offers (:class:`Recorder`, as
:class:`~devices.framebuffer.FrameBuffer` is for frame buffers), and the
film side that a simulated recorder drives (:class:`FilmBack`): the
simulator speaks the protocol and keeps the time, the film back turns the
CRT's light into a latent image (the physics lives with the film, outside
this package)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

from devices.errors import DeviceError

if TYPE_CHECKING:
    import numpy as np

    from devices.matrix3000.protocol import BackReport, Status


class RecorderError(DeviceError):
    """The recorder refused a command; ``code`` is its error code."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class ExposureInterrupted(RecorderError):
    """An exposure began but did not finish: the frame is spoiled."""


class UnexpectedExposure(RecorderError):
    """The film received something other than the exposure asked for."""


class Recorder(ABC):
    """A film recorder behind some transport: a CRT showing a frame
    buffer's video, a filter wheel, and a camera back of roll film. A
    command that cannot be carried out raises :class:`RecorderError`."""

    @abstractmethod
    def identify(self) -> str: ...

    @abstractmethod
    def status(self) -> Status:
        """The frame in the gate, its exposures, the film left, the filter
        and CRT settings and the recorder's flags."""

    @abstractmethod
    def reset(self) -> None:
        """Clears a jammed filter wheel or lost sync; the filter goes blind."""

    @abstractmethod
    def camera_back(self) -> BackReport:
        """The camera back fitted, its magazine's length and the frames its
        film holds."""

    @abstractmethod
    def load_film(self, code: str, frames: int) -> None:
        """A fresh roll of film type ``code`` and ``frames`` frames on the
        still back; frame 1 in the gate."""

    @abstractmethod
    def load_magazine(self, code: str, feet: int) -> None:
        """A fresh magazine of motion-picture film ``code``, ``feet`` feet
        long, on an animation back; frame 1 in the gate."""

    @abstractmethod
    def set_crt(self, brightness: int, contrast: int) -> None: ...

    @abstractmethod
    def select_filter(self, name: str) -> None:
        """Moves the filter wheel to ``name`` (blind, red, green, blue,
        clear) and makes sure it got there."""

    @abstractmethod
    def set_exposure(self, channel: str, milliseconds: int) -> None:
        """The exposure time of ``channel`` (red, green, blue, neutral)."""

    @abstractmethod
    def expose(self, letter: str, seconds_expected: float) -> None:
        """Exposes the frame in the gate once, as channel ``letter`` (R, G,
        B or N); the status must then show exactly this one exposure more
        (else :class:`ExposureInterrupted` or :class:`UnexpectedExposure`)."""

    @abstractmethod
    def advance(self) -> int:
        """Advances the film one frame; returns the new frame number (one
        more, or, when the film was pulled on further, :class:`FilmSkipped`)."""


class FilmSkipped(RecorderError):
    """The film moved on more than one frame: the frames between were left
    unexposed; ``frame`` is the one now in the gate."""

    def __init__(self, message: str, frame: int) -> None:
        super().__init__(message, 0)
        self.frame = frame


@dataclass(frozen=True)
class Gate:
    """The loaded film, as the recorder's status reports it."""

    film: str  # the film type's code
    frame: int  # the frame in the gate, from 1
    length: int  # frames on the roll
    exposures: str  # the gate frame's exposures in order; lower case: interrupted
    fogged: bool  # light reached the gate frame (the door was opened)


@dataclass(frozen=True)
class Shot:
    """One exposure of the frame in the gate: the CRT showing ``video``
    (``(height, width, 3)`` uint8 drive levels) at ``brightness`` and
    ``contrast``, through the filter at ``position`` (1 red, 2 green, 3
    blue, 4 clear) for ``seconds``, of which only ``share`` reached the
    film when the exposure was cut short; recorded as ``letter``."""

    video: np.ndarray
    position: int
    seconds: float
    brightness: int
    contrast: int
    share: float
    letter: str


class FilmBack(ABC):
    """The film in a simulated recorder's camera back, and what light does
    to it. The simulator decides what happens and when; the film back keeps
    the result (in memory, or in a folder that outlives the process)."""

    @abstractmethod
    def knows(self, film: str) -> bool:
        """Whether film type ``film`` can be loaded."""

    @abstractmethod
    def load(self, film: str, frames: int) -> None:
        """A fresh roll of ``frames`` frames of ``film``, frame 1 in the
        gate, replacing whatever was loaded."""

    @abstractmethod
    def gate(self) -> Gate | None:
        """The loaded film, or ``None`` when no film is loaded."""

    @abstractmethod
    def expose(self, shot: Shot) -> None:
        """Adds one exposure to the frame in the gate (film is loaded)."""

    @abstractmethod
    def fog(self) -> None:
        """Light from the opened door reaches the frame in the gate (film
        is loaded)."""

    @abstractmethod
    def advance(self) -> None:
        """The next frame into the gate (film is loaded and the gate frame
        is not the roll's last)."""
