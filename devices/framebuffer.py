"""What every frame-buffer driver offers, and the video side that the
film recorder plugs into."""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, Protocol, TypeVar

from devices.errors import LoadFailed, ProtocolError
from devices.transport import Transport

if TYPE_CHECKING:
    import numpy as np

# numpy is imported where it is used: the command line reads FRAMEBUFFERS
# and CHANNELS from here, and its parser must not load numpy.

FRAMEBUFFERS = ("comtal", "fb8")
"""The frame buffers portray drives, by the name the command line takes."""

CHANNELS = ("red", "green", "blue")
"""The colour channels, in order: a channel's index is its position here."""

LOST_IN_LOAD = "the device lost its memory (power cycle) during the load"
LOST_IN_VERIFICATION = "the device lost its memory (power cycle) during verification"
Parsed = TypeVar("Parsed")


def identity_problem(driver: str, port: str, name: str, expected: str, kind: str) -> str | None:
    """Why a device that answers its identity query with ``name`` is not the
    ``kind`` of device a driver speaks to (``expected``, exactly), or
    ``None`` when it is; an overlong answer is cut for the message."""
    if name == expected:
        return None
    shown = name if len(name) <= 60 else name[:60] + "..."
    return (
        f"{driver} {port}: the device identifies itself as {shown!r}, not as {kind} "
        f"({expected!r}); nothing was sent to it"
    )


def load_verified(
    who: str, restarts: int, load_once: Callable[[], str | None], log: logging.Logger
) -> None:
    """Loads a picture with ``load_once`` (one load and its verification,
    returning what was wrong, or ``None`` when the frame buffer shows the
    picture) up to ``restarts + 1`` times; then :class:`LoadFailed`, whose
    message, beginning with ``who`` (the driver and its port), says why.

    Examples
    --------
    >>> import logging
    >>> outcomes = iter(["a colour map read back differs", None])
    >>> load_verified("demo pipe", 2, lambda: next(outcomes), logging.getLogger("demo"))
    >>> load_verified("demo pipe", 0, lambda: LOST_IN_LOAD, logging.getLogger("demo"))
    Traceback (most recent call last):
    ...
    devices.errors.LoadFailed: demo pipe: the picture could not be loaded and verified in 1 \
tries (the device lost its memory (power cycle) during the load); the frame buffer does not \
show it
    """
    trouble = ""
    for attempt in range(restarts + 1):
        if attempt:
            log.warning("%s: load %d failed (%s); loading again", who, attempt, trouble)
        problem = load_once()
        if problem is None:
            return
        trouble = problem
    raise LoadFailed(
        f"{who}: the picture could not be loaded and verified in {restarts + 1} tries "
        f"({trouble}); the frame buffer does not show it"
    )


class FrameBuffer(ABC):
    """A frame buffer behind some transport."""

    width: int
    height: int

    @abstractmethod
    def identify(self) -> str: ...

    @abstractmethod
    def reset(self) -> None: ...

    @abstractmethod
    def clear(self, value: int = 0) -> None: ...

    @abstractmethod
    def show_grey(self, plane: np.ndarray, lut: np.ndarray | None = None) -> None:
        """Shows a ``(height, width)`` uint8 plane as a grey picture on all
        three guns, through ``lut`` (256 values, e.g. a calibration curve;
        default the identity ramp)."""

    def show_channel_grey(
        self, rgb: np.ndarray, channel: int, lut: np.ndarray | None = None
    ) -> None:
        """Shows one channel (0 red, 1 green, 2 blue) of a ``(height, width,
        3)`` picture as grey: what a film recorder photographs through the
        matching filter."""
        if channel not in (0, 1, 2):
            raise ValueError(f"channel {channel}: expected 0, 1 or 2")
        import numpy as np

        self.show_grey(np.ascontiguousarray(rgb[..., channel]), lut)


@dataclass(eq=False)
class FrameBufferDriver(FrameBuffer):
    """A frame buffer driver on ``transport``: a command whose reply is lost
    or damaged is sent up to ``retries`` times more, a load whose
    verification fails starts up to ``restarts`` times more; ``resent``
    counts the commands sent again."""

    transport: Transport
    retries: int = 5
    restarts: int = 2
    resent: int = field(default=0, init=False)
    driver_name: ClassVar[str]
    """How messages and the log name the driver ("comtal", "fb8")."""
    lost_in_load: ClassVar[str] = LOST_IN_LOAD
    lost_in_verification: ClassVar[str] = LOST_IN_VERIFICATION

    def identity_problem(self, name: str, expected: str, kind: str) -> str | None:
        """:func:`identity_problem` for this driver on its port."""
        return identity_problem(self.driver_name, self.transport.name, name, expected, kind)

    def load_verified(self, load_once: Callable[[], str | None], log: logging.Logger) -> None:
        """:func:`load_verified` with this driver's restarts, named by its port."""
        load_verified(f"{self.driver_name} {self.transport.name}", self.restarts, load_once, log)

    def parsed(self, parse: Callable[[bytes], Parsed], reply: bytes) -> Parsed:
        """``parse(reply)``; a reply it refuses comes from a device of another
        kind, or a broken one, and the :class:`ProtocolError` says so."""
        try:
            return parse(reply)
        except ProtocolError as error:
            raise ProtocolError(
                f"{self.driver_name} {self.transport.name}: {error}: a device of another kind, "
                "or a broken one"
            ) from None


def checked_bytes(pixels: np.ndarray, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``pixels`` as uint8, refusing values outside 0-255 rather than
    wrapping them (300 must not become 44)."""
    import numpy as np

    array = np.asarray(pixels)
    if shape is not None and array.shape != shape:
        raise ValueError(f"expected pixels of shape {shape}, not {array.shape}")
    if array.dtype != np.uint8:
        if array.size and (array.min() < 0 or array.max() > 255):
            raise ValueError(f"8-bit pixels are 0 to 255, not {array.min()} to {array.max()}")
        array = array.astype(np.uint8)
    return np.ascontiguousarray(array)


class VideoSource(Protocol):
    """The displayed picture, as a monitor or film recorder sees it: the
    frame buffer's memory after its colour maps. ``frame_number`` changes
    whenever the picture does."""

    frame_number: int

    def video(self) -> np.ndarray:
        """``(height, width, 3)`` uint8 drive levels of the red, green and
        blue guns."""
        ...


def grey_ramp() -> np.ndarray:
    """The identity grey table: entry ``i`` is ``(i, i, i)`` (256 x 3 uint8)."""
    import numpy as np

    ramp: np.ndarray = np.repeat(np.arange(256, dtype=np.uint8)[:, None], 3, axis=1)
    return ramp


def grey_lut(lut: np.ndarray | None) -> np.ndarray:
    """A 256-entry grey table (256 x 3 uint8) from ``None``, 256 values, or
    256 x 3 values."""
    import numpy as np

    if lut is None:
        return grey_ramp()
    table = np.asarray(lut)
    if table.shape == (256,):
        table = np.repeat(table[:, None], 3, axis=1)
    if table.shape != (256, 3) or table.min() < 0 or table.max() > 255:
        raise ValueError(f"a lookup table is 256 values from 0 to 255, not shape {table.shape}")
    result: np.ndarray = table.astype(np.uint8)
    return result
