"""The optics and photochemistry of the simulated film recorder, on one
spectral grid (380-780 nm, 5 nm). docs/film-simulation.md gives the
sources and the approximations.

* CRT: a P4-like white phosphor, two Gaussian bands (blue near 450 nm,
  yellow near 555 nm) weighted to P4's chromaticity x, y = 0.270, 0.300;
  the tube's gamma, contrast and brightness, and the spot's spread.
* Filters: Kodak Wratten 25, 58, 47 (Eastman Kodak 1945 tables).
* Film: Kodachrome 25: three layers with asymmetric Gaussian spectral
  sensitivities at the published peaks and 0.3-log widths; the published
  characteristic curves (density against relative log exposure, reversal);
  reciprocity failure from the published corrections; cyan, magenta and
  yellow dyes as Gaussians at the published peaks and widths.
* Viewing: the Kinoton 75P xenon projector lamp.
* Motion-picture negative, Kodak VISION3 50D (the ``film_...`` functions,
  which give Kodachrome 25's results unchanged for it): the published
  sensitivities, a speed of ISO 50, reciprocity from a published table,
  and the film-table times solved for the filters' crosstalk. Its
  development and printing are ``recorder.sim.lab``'s.
"""

from __future__ import annotations

import math
from functools import cache
from importlib import resources

import numpy as np

from recorder.films import FILMS

WAVELENGTHS = np.arange(380.0, 781.0, 5.0)
STEP_NM = 5.0
FILTER_POSITIONS = {0: "blind", 1: "red", 2: "green", 3: "blue", 4: "clear"}

# Reciprocity: extra exposure (stops) Kodachrome 25 needs at these times
# (s); none at 1/10 s and shorter (Kodak: reciprocity holds from about
# 1/10 s down to 1/1000 s for most films).
RECIPROCITY_SECONDS = np.array([0.1, 1, 2, 4, 8, 15, 30, 60], dtype=float)
RECIPROCITY_STOPS = np.array([0.0, 0.5, 1.0, 1.3, 1.5, 2.0, 2.5, 3.5])

# The layers' exposure at relative log exposure 0: the film's speed in
# the simulator's units (phosphor radiance x filter x sensitivity x s).
REFERENCE_EXPOSURE = 1.72
BASE_DENSITY = 0.05
CRT_GAMMA = 2.4
SPOT_SIGMA = (0.5, 0.6)  # the CRT spot's spread, in lines and pixels


def _csv(name: str) -> np.ndarray:
    text = resources.files("recorder").joinpath(f"data/{name}").read_text()
    rows = [line for line in text.splitlines() if line and not line.startswith("#")]
    return np.loadtxt(rows[1:], delimiter=",")


def _gaussian(peak: float, sigma_left: float, sigma_right: float) -> np.ndarray:
    sigma = np.where(peak > WAVELENGTHS, sigma_left, sigma_right)
    result: np.ndarray = np.exp(-0.5 * ((WAVELENGTHS - peak) / sigma) ** 2)
    return result


def _sigma(half_width_nm: float) -> float:
    """The Gaussian sigma whose value falls to half (0.3 log) at this distance."""
    return float(half_width_nm / np.sqrt(2 * np.log(2)))


@cache
def phosphor() -> np.ndarray:
    """The CRT's white emission at full drive (peak 1)."""
    spectrum = _gaussian(450.0, 18.0, 18.0) + 0.65 * _gaussian(555.0, 40.0, 40.0)
    result: np.ndarray = spectrum / spectrum.max()
    return result


@cache
def filters() -> dict[int, np.ndarray]:
    """Transmittance (0-1) by filter-wheel position: blind, red, green,
    blue, clear. Below 400 nm the tables are extended linearly to 0 at
    380 nm, above 700 nm held at their last value."""
    table = _csv("wratten-25-58-47.csv")
    extended_w = np.concatenate([[380.0], table[:, 0]])
    result = {0: np.zeros_like(WAVELENGTHS), 4: np.ones_like(WAVELENGTHS)}
    for position, column in ((1, 1), (2, 2), (3, 3)):
        values = np.concatenate([[0.0], table[:, column] / 100.0])
        result[position] = np.interp(WAVELENGTHS, extended_w, values)
    return result


@cache
def sensitivities() -> np.ndarray:
    """Spectral sensitivity of the red-, green- and blue-recording layers
    (rows), peak 1: peaks 651, 553, 423 nm; within 0.3 log from 588 to
    671, 498 to 581, 410 to 484 nm."""
    return np.stack(
        [
            _gaussian(651.0, _sigma(651 - 588), _sigma(671 - 651)),
            _gaussian(553.0, _sigma(553 - 498), _sigma(581 - 553)),
            _gaussian(423.0, _sigma(423 - 410), _sigma(484 - 423)),
        ]
    )


@cache
def dyes() -> np.ndarray:
    """Spectral density of the cyan, magenta and yellow dyes (rows), peak 1:
    peaks 643, 539, 445 nm; half maximum at 607-694, 491-586, 421-487 nm."""
    return np.stack(
        [
            _gaussian(643.0, _sigma(643 - 607), _sigma(694 - 643)),
            _gaussian(539.0, _sigma(539 - 491), _sigma(586 - 539)),
            _gaussian(445.0, _sigma(445 - 421), _sigma(487 - 445)),
        ]
    )


@cache
def characteristic_curves() -> tuple[np.ndarray, np.ndarray]:
    """Relative log exposure (increasing) and density of each layer."""
    table = _csv("kodachrome25-characteristic.csv")
    return table[:, 0], table[:, 1:4].T


def density_of(log_exposure: np.ndarray, layer: int) -> np.ndarray:
    """Diffuse density of a layer at relative log exposures; beyond the
    table the curve is flat (Dmax below, Dmin above)."""
    log_h, densities = characteristic_curves()
    result: np.ndarray = np.interp(log_exposure, log_h, densities[layer])
    return result


def reciprocity_factor(seconds: float) -> float:
    """The share of an exposure of this duration that counts (1 when
    reciprocity holds): 2 ** -stops, the stops interpolated in log time."""
    if seconds <= RECIPROCITY_SECONDS[0]:
        return 1.0
    stops = np.interp(np.log10(seconds), np.log10(RECIPROCITY_SECONDS), RECIPROCITY_STOPS)
    if seconds > RECIPROCITY_SECONDS[-1]:
        slope = (RECIPROCITY_STOPS[-1] - RECIPROCITY_STOPS[-2]) / np.log10(60 / 30)
        stops = RECIPROCITY_STOPS[-1] + slope * np.log10(seconds / 60)
    return float(2.0**-stops)


def layer_response(position: int) -> np.ndarray:
    """Exposure rate of each layer per unit of CRT light (full drive = 1)
    through the filter at ``position``: the sums of phosphor x filter x
    sensitivity over wavelength. The off-diagonal terms are crosstalk."""
    light = phosphor() * filters()[position]
    result: np.ndarray = sensitivities() @ light * STEP_NM
    return result


@cache
def lamp() -> np.ndarray:
    table = _csv("kinoton-75p.csv")
    result: np.ndarray = np.interp(WAVELENGTHS, table[:, 0], table[:, 1])
    return result


@cache
def observer() -> np.ndarray:
    """CIE 1931 2-degree matching functions on the grid (rows x, y, z)."""
    from portray.spectral import _table

    table = _table()
    return np.stack([np.interp(WAVELENGTHS, table[:, 0], table[:, i]) for i in (1, 2, 3)])


def projected_xyz(dye_densities: np.ndarray) -> np.ndarray:
    """XYZ of slide areas projected with the lamp, from ``(..., 3)`` cyan,
    magenta and yellow dye densities (base density added); Y = 1 for the
    open gate (no film)."""
    spectral_density = dye_densities @ dyes() + BASE_DENSITY
    transmittance = np.power(10.0, -spectral_density)
    weights = observer() * lamp()
    white_y = weights[1].sum()
    result: np.ndarray = transmittance @ (weights.T / white_y)
    return result


def crt_light(video: np.ndarray, brightness: int = 128, contrast: int = 200) -> np.ndarray:
    """Relative light of the monochrome CRT (1 at full drive, default
    settings) for a video picture: the drive (mean of the three
    signals), contrast and brightness, the tube's gamma, and the spot."""
    drive = np.asarray(video, dtype=float).mean(axis=2) / 255.0
    signal = np.clip(drive * (contrast / 200.0) + (brightness - 128) / 1280.0, 0.0, 1.0)
    return _blur(np.power(signal, CRT_GAMMA), SPOT_SIGMA)


def exposure_of(
    video: np.ndarray, position: int, seconds: float, brightness: int = 128, contrast: int = 200
) -> np.ndarray:
    """The ``(3, h, w)`` exposure one shot of the CRT showing ``video``
    through the filter at ``position`` for ``seconds`` adds to each layer."""
    light = crt_light(video, brightness, contrast)
    rates = layer_response(position) * seconds * reciprocity_factor(seconds)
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
        rates = layer_response(position) * seconds * reciprocity_factor(seconds)
        exposure += rates * light[..., position - 1, None]
    log_h = np.log10(np.maximum(exposure, 1e-12) / REFERENCE_EXPOSURE)
    return np.stack([density_of(log_h[..., layer], layer) for layer in range(3)])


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


# The motion-picture negative, Kodak VISION3 50D (``recorder/data/vision3-50d-*``).
# Reciprocity: Silbersalz35's table for their re-spooled 50D, none up to
# 10 s, then the time needed for a metered 30, 60, ... 500 s.
NEGATIVE_RECIPROCITY_SECONDS = np.array([10, 30, 60, 90, 120, 180, 300, 500], dtype=float)
NEGATIVE_RECIPROCITY_STOPS = np.log2(
    np.array([10, 40, 90, 140, 190, 300, 530, 950]) / NEGATIVE_RECIPROCITY_SECONDS
)
# Speed: ISO 50 against Kodachrome 25's 25, so the green layer's log
# exposure 0 is half Kodachrome's reference exposure. Each layer's
# reference is what a 5500 K daylight grey gives it there, so that such a
# grey develops at one log exposure in every layer, as the sheet measured.
NEGATIVE_GREEN_REFERENCE = REFERENCE_EXPOSURE / 2
DAYLIGHT_KELVIN = 5500.0
# Full drive lands here: the top of the negative's straight section.
NEGATIVE_WHITE_LOG_EXPOSURE = 1.2


def is_negative(film: str) -> bool:
    """Whether ``film`` is the motion-picture negative (not Kodachrome).

    Examples
    --------
    >>> is_negative("V16"), is_negative("K25")
    (True, False)
    """
    return FILMS[film].stock == "vision3-50d"


@cache
def negative_table() -> np.ndarray:
    """The negative's spectral table on the grid: wavelength, the red-,
    green- and blue-layer sensitivities, the cyan, magenta and yellow
    dyes (peak 1) and D-min (base and mask).

    Examples
    --------
    >>> negative_table().shape
    (81, 8)
    """
    table = _csv("vision3-50d-spectral.csv")
    if not np.array_equal(table[:, 0], WAVELENGTHS):
        raise ValueError("vision3-50d-spectral.csv: not on the 380-780 nm, 5 nm grid")
    return table


def film_sensitivities(film: str) -> np.ndarray:
    """Spectral sensitivity of ``film``'s red-, green- and blue-recording
    layers (rows).

    Examples
    --------
    >>> film_sensitivities("V16").shape
    (3, 81)
    >>> bool(np.array_equal(film_sensitivities("K25"), sensitivities()))
    True
    """
    if is_negative(film):
        result: np.ndarray = negative_table()[:, 1:4].T
        return result
    return sensitivities()


def planck(kelvin: float) -> np.ndarray:
    """Relative spectral radiance of a black body on the grid (peak 1).

    Examples
    --------
    >>> float(WAVELENGTHS[planck(5500.0).argmax()])  # Wien: 2898 um K / 5500 K
    525.0
    """
    metres = WAVELENGTHS * 1e-9
    radiance = 1.0 / (metres**5 * np.expm1(1.4387769e-2 / (metres * kelvin)))
    result: np.ndarray = radiance / radiance.max()
    return result


@cache
def negative_reference() -> np.ndarray:
    """Each negative layer's exposure at its relative log exposure 0.

    Examples
    --------
    >>> negative_reference().round(2).tolist()
    [0.72, 0.86, 1.44]
    """
    per_layer = film_sensitivities("V16") @ planck(DAYLIGHT_KELVIN)
    result: np.ndarray = NEGATIVE_GREEN_REFERENCE * per_layer / per_layer[1]
    return result


def reference_exposures(film: str) -> np.ndarray:
    """The exposure of each of ``film``'s layers at relative log exposure 0.

    Examples
    --------
    >>> reference_exposures("K25").tolist()
    [1.72, 1.72, 1.72]
    """
    if is_negative(film):
        return negative_reference()
    return np.full(3, REFERENCE_EXPOSURE)


def film_reciprocity_factor(seconds: float, film: str) -> float:
    """:func:`reciprocity_factor` for ``film``: Kodachrome 25's, or the
    negative's (none up to 10 s; the stops interpolated in log time and
    extended past 500 s along the last step).

    Examples
    --------
    >>> film_reciprocity_factor(4.0, "V35")
    1.0
    >>> round(film_reciprocity_factor(60.0, "V35"), 3)  # 60 s counts as 40
    0.667
    """
    if not is_negative(film):
        return reciprocity_factor(seconds)
    table_s, table_stops = NEGATIVE_RECIPROCITY_SECONDS, NEGATIVE_RECIPROCITY_STOPS
    if seconds <= table_s[0]:
        return 1.0
    logs = np.log10(table_s)
    stops = float(np.interp(np.log10(seconds), logs, table_stops))
    if seconds > table_s[-1]:
        slope = (table_stops[-1] - table_stops[-2]) / (logs[-1] - logs[-2])
        stops = float(table_stops[-1] + slope * (np.log10(seconds) - logs[-1]))
    return float(2.0**-stops)


def film_layer_response(position: int, film: str) -> np.ndarray:
    """:func:`layer_response` for ``film``'s layers.

    Examples
    --------
    >>> bool(np.array_equal(film_layer_response(1, "K25"), layer_response(1)))
    True
    >>> film_layer_response(1, "V16").round(3).tolist()  # red filter: mostly the red layer
    [2.275, 0.027, 0.0]
    """
    light = phosphor() * filters()[position]
    result: np.ndarray = film_sensitivities(film) @ light * STEP_NM
    return result


def film_exposure_of(
    video: np.ndarray,
    position: int,
    seconds: float,
    film: str,
    brightness: int = 128,
    contrast: int = 200,
) -> np.ndarray:
    """:func:`exposure_of` for ``film``: the ``(3, h, w)`` exposure one shot
    adds to its layers (Kodachrome 25's is :func:`exposure_of`'s exactly).

    Examples
    --------
    >>> white = np.full((2, 2, 3), 255.0)
    >>> film_exposure_of(white, 2, 2.138, "V16").shape
    (3, 2, 2)
    """
    if not is_negative(film):
        return exposure_of(video, position, seconds, brightness, contrast)
    light = crt_light(video, brightness, contrast)
    rates = film_layer_response(position, film) * seconds * film_reciprocity_factor(seconds, film)
    result: np.ndarray = rates[:, None, None] * light[None, :, :]
    return result


def balanced_exposure_ms(film: str) -> dict[str, int]:
    """The negative's film-table times: the red, green and blue exposures
    at full drive that together put every layer at
    :data:`NEGATIVE_WHITE_LOG_EXPOSURE` (the three filters' crosstalk
    solved for; reciprocity holds at these times).

    Examples
    --------
    >>> from recorder.films import FILMS
    >>> balanced_exposure_ms("V16") == FILMS["V16"].exposure_ms
    True
    """
    rates = np.stack([film_layer_response(position, film) for position in (1, 2, 3)], axis=1)
    aim = reference_exposures(film) * 10.0**NEGATIVE_WHITE_LOG_EXPOSURE
    seconds = np.linalg.solve(rates, aim)
    if seconds.max() > NEGATIVE_RECIPROCITY_SECONDS[0]:
        raise ValueError(f"{film}: the balanced exposures leave the reciprocity range")
    return {
        name: round(float(s) * 1000)
        for name, s in zip(("red", "green", "blue"), seconds, strict=True)
    }
