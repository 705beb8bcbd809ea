"""The Matrix Model 3000 control protocol (docs/protocols/matrix3000.md):
ASCII commands ending in CR, one reply each ending in CR, ``R`` when the
action is complete or ``E`` and a two-digit hexadecimal code. No I/O."""

from __future__ import annotations

import re
from dataclasses import dataclass

from devices.errors import ProtocolError

IDENTITY = "MATRIX 3000 V1.2"
LINE_LIMIT = 80  # characters in a command line before its CR
# ETX CR: makes whatever partial line the recorder holds malformed, so it is
# answered E80 and never carried out (the resynchronisation of the protocol).
# ETX because no one-bit error makes it a command: its neighbours are control
# bytes, "#" and "C" (CAN's include "X", EXPOSE).
RESYNC = b"\x03\r"
CHANNEL_LETTERS = {"red": "R", "green": "G", "blue": "B", "neutral": "N"}
FILTERS = {"blind": 0, "red": 1, "green": 2, "blue": 3, "clear": 4}
# The channel letter of what each filter position puts on the film (none
# through the blind position, N through the clear one).
POSITION_LETTERS = {1: "R", 2: "G", 3: "B", 4: "N"}
FILM_TYPES = ("K25",)  # the film types the still back loads (L); another is E81

# How long the recorder's actions take (seconds; the protocol's timing table).
FILTER_CHANGE = 0.8  # per position the wheel moves
SHUTTER = 0.05
ADVANCE = 1.5  # the still back's film advance
LOAD = 2.0
CRT_SETTLE = 0.3  # the CRT must show one picture this long before an exposure


@dataclass(frozen=True)
class CameraBack:
    """A camera back the recorder can be fitted with: ``code`` as ``K``
    reports it, ``name`` as portray's options name it, the film types it
    loads, and for an animation back its magazines' lengths in feet and
    frames per foot (the still back takes rolls counted in frames). The
    frame counter and frames left are ``digits`` long in every reply."""

    code: str
    name: str
    description: str
    films: tuple[str, ...]
    frames_per_foot: int | None = None
    magazines: tuple[int, ...] = ()
    digits: int = 3
    advance: float = ADVANCE

    @property
    def animation(self) -> bool:
        return self.frames_per_foot is not None

    def frames(self, feet: int) -> int:
        """Frames on a magazine of ``feet`` feet."""
        if self.frames_per_foot is None:
            raise ValueError(f"the {self.description} takes no magazines")
        return feet * self.frames_per_foot


# The motion-picture films the animation backs load, one per gauge (Kodak
# VISION3 50D: 7203 in 16 mm, 5203 in 35 mm).
MOTION_FILM_TYPES = ("V16", "V35")
MAGAZINES = (100, 400)  # feet
# Pin-registered single-frame advance: the claw pulls one frame down and the
# pins enter the perforations (docs/protocols/matrix3000.md, Timing).
ANIMATION_ADVANCE = 0.5
BACKS = {
    back.name: back
    for back in (
        CameraBack("S35", "still", "35 mm still back", FILM_TYPES),
        CameraBack(
            "A16",
            "16mm",
            "16 mm animation back",
            ("V16",),
            frames_per_foot=40,
            magazines=MAGAZINES,
            digits=5,
            advance=ANIMATION_ADVANCE,
        ),
        CameraBack(
            "A35",
            "35mm",
            "35 mm animation back",
            ("V35",),
            frames_per_foot=16,
            magazines=MAGAZINES,
            digits=5,
            advance=ANIMATION_ADVANCE,
        ),
    )
}
STILL_BACK = BACKS["still"]


def camera_back(name: str) -> CameraBack:
    """The camera back named ``name`` (``still``, ``16mm``, ``35mm``).

    Examples
    --------
    >>> back = camera_back("16mm")
    >>> back.code, back.frames(100), back.frames(400)
    ('A16', 4000, 16000)
    >>> camera_back("8mm")
    Traceback (most recent call last):
    ValueError: camera back '8mm': expected one of still, 16mm, 35mm
    """
    try:
        return BACKS[name]
    except KeyError:
        raise ValueError(f"camera back {name!r}: expected one of {', '.join(BACKS)}") from None


@dataclass(frozen=True)
class BackReport:
    """The reply to ``K``: the back fitted, the length in feet of the
    magazine on it (0: none, or the still back's roll film) and the frames
    its film holds (0: no film)."""

    back: CameraBack
    feet: int
    frames: int


BACK_REPLY = re.compile(r"R K=([A-Z0-9]{3}) M=(\d{3}) N=(\d{5})")


def back_line(report: BackReport) -> str:
    return f"R K={report.back.code} M={report.feet:03d} N={report.frames:05d}"


def parse_back(line: str) -> BackReport:
    match = BACK_REPLY.fullmatch(line)
    backs = {back.code: back for back in BACKS.values()}
    if match is None or match.group(1) not in backs:
        raise ProtocolError(f"not a camera back reply: {line!r}")
    return BackReport(backs[match.group(1)], int(match.group(2)), int(match.group(3)))


class Flags:
    NO_SYNC = 0x01
    BUSY = 0x02
    OUT_OF_FILM = 0x04
    DOOR_OPEN = 0x08
    FILTER_JAMMED = 0x10
    NO_FILM = 0x20
    FOGGED = 0x40  # the door was opened while this frame was in the gate


ERRORS = {
    0x01: "no video sync",
    0x02: "busy",
    0x04: "out of film",
    0x08: "camera door open",
    0x10: "filter wheel jammed",
    0x20: "no film loaded",
    0x40: "exposure interrupted",
    0x80: "bad command",
    0x81: "value out of range",
}


def command(text: str) -> bytes:
    """A command line as sent: ASCII and the CR that ends it."""
    return text.encode("ascii") + b"\r"


@dataclass(frozen=True)
class Status:
    frame: int
    left: int
    filter: int
    shutter_open: bool
    exposures: str  # letters of this frame's exposures, lower case if interrupted
    film: str
    brightness: int
    contrast: int
    flags: int
    # The width of F and L: 3 on the still back, 5 on the animation backs.
    digits: int = 3

    @property
    def completed(self) -> list[str]:
        return [letter for letter in self.exposures if letter.isupper()]

    @property
    def interrupted(self) -> bool:
        return any(letter.islower() for letter in self.exposures)


STATUS = re.compile(
    r"R F=(\d{3}|\d{5}) L=(\d{3}|\d{5}) W=([0-4]) H=([01]) E=([RGBNrgbn]*|-) T=(\w{3}|---) "
    r"B=(\d{3}) C=(\d{3}) X=([0-9A-F]{2})"
)


def status_line(status: Status) -> str:
    digits = status.digits
    return (
        f"R F={status.frame:0{digits}d} L={status.left:0{digits}d} W={status.filter} "
        f"H={int(status.shutter_open)} "
        f"E={status.exposures or '-'} T={status.film} B={status.brightness:03d} "
        f"C={status.contrast:03d} X={status.flags:02X}"
    )


def parse_status(line: str) -> Status:
    match = STATUS.fullmatch(line)
    if match is None or len(match.group(1)) != len(match.group(2)):
        raise ProtocolError(f"not a status reply: {line!r}")
    frame, left, position, shutter, exposures, film, brightness, contrast, flags = match.groups()
    return Status(
        int(frame),
        int(left),
        int(position),
        shutter == "1",
        "" if exposures == "-" else exposures,
        film,
        int(brightness),
        int(contrast),
        int(flags, 16),
        len(frame),
    )
