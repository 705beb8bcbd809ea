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
FILM_TYPES = ("K25",)  # the film types version 1.2 loads (L); another is E81

# How long the recorder's actions take (seconds; the protocol's timing table).
FILTER_CHANGE = 0.8  # per position the wheel moves
SHUTTER = 0.05
ADVANCE = 1.5
LOAD = 2.0
CRT_SETTLE = 0.3  # the CRT must show one picture this long before an exposure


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

    @property
    def completed(self) -> list[str]:
        return [letter for letter in self.exposures if letter.isupper()]

    @property
    def interrupted(self) -> bool:
        return any(letter.islower() for letter in self.exposures)


STATUS = re.compile(
    r"R F=(\d{3}) L=(\d{3}) W=([0-4]) H=([01]) E=([RGBNrgbn]*|-) T=(\w{3}|---) "
    r"B=(\d{3}) C=(\d{3}) X=([0-9A-F]{2})"
)


def status_line(status: Status) -> str:
    return (
        f"R F={status.frame:03d} L={status.left:03d} W={status.filter} "
        f"H={int(status.shutter_open)} "
        f"E={status.exposures or '-'} T={status.film} B={status.brightness:03d} "
        f"C={status.contrast:03d} X={status.flags:02X}"
    )


def parse_status(line: str) -> Status:
    match = STATUS.fullmatch(line)
    if match is None:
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
    )
