"""Film types the recorder knows: what a recorder's film-specific tables
hold (the QCR-Z's internal LUTs). The exposure times are each channel's
time at full drive, CRT brightness 128 and contrast 200, that puts white
at the top of the film's straight section; for the simulated recorder
they come from its model (``tests/recorder`` checks that), for a real
one from calibration. A motion-picture stock (``motion_picture``) is a
camera negative in a gauge (16 or 35 mm), developed and printed onto
print film (``recorder.sim.lab``); ``frames`` is then a 100 ft roll's."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FilmType:
    code: str
    name: str
    frames: int
    exposure_ms: dict[str, int]
    stock: str = "kodachrome25"  # whose data recorder.sim.physics uses
    gauge_mm: int = 35
    motion_picture: bool = False
    # The display profile a shoot on this film maps its pictures with.
    profile: str = "film-recorder"


FILMS = {
    "K25": FilmType(
        "K25", "Kodachrome 25 (35 mm slide)", 36, {"red": 1606, "green": 510, "blue": 389}
    ),
    # Kodak VISION3 50D: 7203 is the 16 mm and 5203 the 35 mm coating of
    # one emulsion; 40 and 16 frames a foot.
    "V16": FilmType(
        "V16",
        "Kodak VISION3 50D 7203 (16 mm negative, printed on 3383)",
        4000,
        {"red": 4974, "green": 2138, "blue": 1728},
        stock="vision3-50d",
        gauge_mm=16,
        motion_picture=True,
        profile="film-recorder-vision3",
    ),
    "V35": FilmType(
        "V35",
        "Kodak VISION3 50D 5203 (35 mm negative, printed on 2383)",
        1600,
        {"red": 4974, "green": 2138, "blue": 1728},
        stock="vision3-50d",
        gauge_mm=35,
        motion_picture=True,
        profile="film-recorder-vision3",
    ),
}
DEFAULT_FILM = "K25"


def film_type(code: str) -> FilmType:
    try:
        return FILMS[code]
    except KeyError:
        raise ValueError(f"film type {code!r}: expected one of {', '.join(FILMS)}") from None
