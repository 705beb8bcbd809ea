"""The spectral data calibration works with, on 380-780 nm at 5 nm: the
camera's sensitivities, the ColorChecker's reflectances, the light box,
and the CIE 1931 observer (shipped as data: colour-science is not imported
at run time)."""

from __future__ import annotations

from functools import cache
from importlib import resources

import numpy as np

WAVELENGTHS = np.arange(380.0, 781.0, 5.0)


def _table(name: str) -> tuple[list[str], np.ndarray]:
    text = resources.files("calibration").joinpath(f"data/{name}").read_text()
    rows = [line for line in text.splitlines() if line and not line.startswith("#")]
    header = rows[0].split(",")[1:]
    return header, np.loadtxt(rows[1:], delimiter=",")[:, 1:]


@cache
def camera_sensitivities() -> np.ndarray:
    """``(3, 81)``: the camera's red, green and blue sensitivities."""
    sensitivities: np.ndarray = _table("nikon-5100-npl.csv")[1].T
    return sensitivities


@cache
def colorchecker() -> tuple[list[str], np.ndarray]:
    """The 24 patch names (row by row from dark skin) and ``(24, 81)``
    reflectances."""
    names, values = _table("colorchecker-ohta.csv")
    return names, values.T


@cache
def light_box() -> np.ndarray:
    return _table("d50.csv")[1][:, 0]


@cache
def observer() -> np.ndarray:
    """``(3, 81)`` CIE 1931 2-degree matching functions."""
    from portray.spectral import _table as cie

    table = cie()
    return np.stack([np.interp(WAVELENGTHS, table[:, 0], table[:, i]) for i in (1, 2, 3)])


def xyz_under_light_box(spectra: np.ndarray) -> np.ndarray:
    """XYZ of reflectances or transmittances ``(..., 81)`` on the light box,
    scaled so that a perfect white has Y = 1."""
    weights = observer() * light_box()
    result: np.ndarray = spectra @ weights.T / weights[1].sum()
    return result


def light_box_white() -> np.ndarray:
    return xyz_under_light_box(np.ones(len(WAVELENGTHS)))
