"""Film types the recorder knows: what a recorder's film-specific tables
hold (the QCR-Z's internal LUTs). The exposure times are each channel's
time at full drive, CRT brightness 128 and contrast 200, that puts white
at the top of the film's straight section; for the simulated recorder
they come from its model (``tests/recorder`` checks that), for a real
one from calibration."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FilmType:
    code: str
    name: str
    frames: int
    exposure_ms: dict[str, int]


FILMS = {
    "K25": FilmType(
        "K25", "Kodachrome 25 (35 mm slide)", 36, {"red": 1606, "green": 510, "blue": 389}
    ),
}
DEFAULT_FILM = "K25"


def film_type(code: str) -> FilmType:
    try:
        return FILMS[code]
    except KeyError:
        raise ValueError(f"film type {code!r}: expected one of {', '.join(FILMS)}") from None
