"""The laboratory for the motion-picture negative: a frame of Kodak VISION3
50D is developed (ECN-2) into Status M densities with its grain, printed
onto Kodak VISION Color Print Film 2383/3383 (ECP-2E) with printer lights
balanced once for the stock, and the print projected with the Kinoton 75P
xenon lamp. ``docs/film-simulation.md`` ("Motion-picture film") gives the
sources and the approximations; the data are in ``recorder/data/``.

* Negative: each layer's density from its characteristic curve at the
  layer's log exposure; its dye (peak 1) adds that density above the
  curve's minimum to the D-min spectrum (base and orange mask).
* Print: each print layer's exposure is the printer lamp through the
  negative, weighed by the layer's sensitivity, times its printer light;
  its density from the print's curve; the three dyes (peak 1) add up.
* Printer lights: full drive on the negative prints as a neutral at
  :data:`PRINT_WHITE_Y` of the clearest print's luminance.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from recorder.films import FILMS
from recorder.sim import physics

# A full-drive white prints at this share of the clearest print's Y: a
# highlight just above the print's toe, neutral under the xenon lamp.
PRINT_WHITE_Y = 0.6
PRINTER_KELVIN = 3200.0  # a tungsten printer lamp; a UV filter cuts below 400 nm
# Diffuse RMS granularity of the negative at density 1.0 through a 48 um
# aperture (x1000 = 4): no figure for 5203 was found; this is the one
# published for a comparable fine colour negative (Fujicolor 100).
GRAIN_RMS_48UM = 0.004
GRAIN_APERTURE_UM2 = math.pi * 24.0**2
# The camera aperture (mm, width x height) each gauge exposes.
CAMERA_APERTURE_MM = {16: (10.26, 7.49), 35: (24.89, 18.67)}
BAND_ROWS = 32  # rows converted to spectra at a time (memory: rows x width x 81)


def _csv(name: str) -> np.ndarray:
    return physics._csv(name)


@cache
def negative_curves() -> tuple[np.ndarray, np.ndarray]:
    """Relative log exposure (increasing) and Status M density of each
    negative layer (rows).

    Examples
    --------
    >>> log_h, densities = negative_curves()
    >>> densities[:, 0].tolist()  # D-min: base and orange mask
    [0.163, 0.572, 0.852]
    """
    table = _csv("vision3-50d-characteristic.csv")
    return table[:, 0], table[:, 1:4].T


@cache
def print_table() -> np.ndarray:
    """The print film's spectral table on the grid: wavelength, the red-,
    green- and blue-layer sensitivities, cyan, magenta and yellow dyes.

    Examples
    --------
    >>> print_table().shape
    (81, 7)
    """
    table = _csv("kodak-2383-spectral.csv")
    if not np.array_equal(table[:, 0], physics.WAVELENGTHS):
        raise ValueError("kodak-2383-spectral.csv: not on the 380-780 nm, 5 nm grid")
    return table


@cache
def print_curves() -> tuple[np.ndarray, np.ndarray]:
    """Log exposure (increasing) and Status A density of each print layer.

    Examples
    --------
    >>> log_h, densities = print_curves()
    >>> densities.min(axis=1).round(2).tolist(), densities.max(axis=1).round(1).tolist()
    ([0.05, 0.05, 0.11], [4.1, 4.1, 4.1])
    """
    table = _csv("kodak-2383-characteristic.csv")
    return table[:, 0], table[:, 1:4].T


@cache
def print_dyes() -> np.ndarray:
    """The print's cyan, magenta and yellow dye densities (rows), peak 1.

    Examples
    --------
    >>> physics.WAVELENGTHS[print_dyes().argmax(axis=1)].tolist()
    [660.0, 540.0, 450.0]
    """
    dyes = print_table()[:, 4:7].T
    result: np.ndarray = dyes / dyes.max(axis=1, keepdims=True)
    return result


@cache
def printer_lamp() -> np.ndarray:
    """The printer's light: a 3200 K lamp, nothing below 400 nm (peak 1).

    Examples
    --------
    >>> float(printer_lamp()[physics.WAVELENGTHS < 400].max())
    0.0
    """
    result: np.ndarray = physics.planck(PRINTER_KELVIN) * (physics.WAVELENGTHS >= 400.0)
    return result


def grain_sigma(film: str, height: int, width: int) -> float:
    """The negative's RMS density fluctuation at density 1.0 for one pixel
    of a ``height`` x ``width`` frame: the 48 um figure scaled by Selwyn's
    law (sigma x sqrt(area) constant) to the pixel's area on the gauge.

    Examples
    --------
    >>> round(grain_sigma("V16", 512, 512), 4)
    0.0099
    >>> round(grain_sigma("V35", 512, 512), 4)
    0.004
    """
    frame_w, frame_h = CAMERA_APERTURE_MM[FILMS[film].gauge_mm]
    pixel_um2 = (frame_w * 1000 / width) * (frame_h * 1000 / height)
    return GRAIN_RMS_48UM * math.sqrt(GRAIN_APERTURE_UM2 / pixel_um2)


def negative_densities(
    latent: np.ndarray, film: str, frame: int | None = None, seed: int = 0
) -> np.ndarray:
    """Status M density ``(3, ...)`` of the developed negative from its
    latent image ``(3, ...)``; with ``frame``, with grain: Gaussian, its
    sigma :func:`grain_sigma` times sqrt(D), seeded by ``seed`` and the
    frame's index, so a frame develops the same every time.

    Examples
    --------
    >>> grey = physics.reference_exposures("V16")[:, None]  # log exposure 0
    >>> negative_densities(grey, "V16").round(2).ravel().tolist()
    [0.93, 1.45, 1.7]
    """
    reference = physics.reference_exposures(film).reshape((3,) + (1,) * (latent.ndim - 1))
    log_h = np.log10(np.maximum(latent, 1e-12) / reference)
    axis, curves = negative_curves()
    densities = np.stack([np.interp(log_h[layer], axis, curves[layer]) for layer in range(3)])
    if frame is None:
        return densities
    sigma = grain_sigma(film, latent.shape[-2], latent.shape[-1])
    noise = np.random.default_rng([seed, frame]).standard_normal(latent.shape)
    result: np.ndarray = np.maximum(densities + sigma * np.sqrt(densities) * noise, 0.0)
    return result


def _transmitted(
    densities: np.ndarray,
    floor: np.ndarray,
    dyes: np.ndarray,
    base: np.ndarray,
    weights: np.ndarray,
) -> np.ndarray:
    """``(3, ...)`` layer densities as light: the spectral density ``base``
    plus each dye times its density above ``floor``, as transmittance,
    summed against ``weights`` (rows); in bands of rows to bound memory."""
    # Only wavelengths that some weight sees; single precision (the
    # spectra's own precision is far coarser) halves the time.
    seen = np.flatnonzero(np.any(weights != 0, axis=0))
    scale = np.float32(-math.log(10.0))
    dyes32 = (dyes[:, seen] * scale).astype(np.float32)
    base32 = (base[seen] * scale).astype(np.float32)
    weights32 = weights[:, seen].T.astype(np.float32)
    shape = densities.shape[1:]
    flat = (np.moveaxis(densities, 0, -1).reshape(-1, 3) - floor).astype(np.float32)
    np.maximum(flat, 0.0, out=flat)
    out = np.empty((flat.shape[0], weights.shape[0]))
    step = BAND_ROWS * (shape[-1] if shape else 1)
    for start in range(0, flat.shape[0], step):
        spectral = flat[start : start + step] @ dyes32
        spectral += base32
        out[start : start + step] = np.exp(spectral, out=spectral) @ weights32
    return np.moveaxis(out.reshape(*shape, weights.shape[0]), -1, 0)


def print_exposure(negative: np.ndarray) -> np.ndarray:
    """The ``(3, ...)`` exposure of each print layer through ``negative``
    (Status M densities ``(3, ...)``) with every printer light at 1.

    Examples
    --------
    >>> clear, dense = print_exposure(np.array([[0.2, 2.0], [0.6, 2.4], [0.9, 2.6]])).T
    >>> bool(np.all(clear > dense))
    True
    """
    table = physics.negative_table()
    _, curves = negative_curves()
    weights = print_table()[:, 1:4].T * printer_lamp() * physics.STEP_NM
    return _transmitted(negative, curves[:, 0], table[:, 4:7].T, table[:, 7], weights)


def projected(prints: np.ndarray) -> np.ndarray:
    """XYZ ``(3, ...)`` of print areas of Status A densities ``(3, ...)``
    projected with the lamp; Y = 1 for the open gate.

    Examples
    --------
    >>> projected(np.zeros((3, 1)))[1].round(6).tolist()
    [1.0]
    """
    weights = physics.observer() * physics.lamp()
    weights = weights / weights[1].sum()
    return _transmitted(prints, np.zeros(3), print_dyes(), np.zeros_like(weights[0]), weights)


@cache
def clearest_print() -> np.ndarray:
    """XYZ of the clearest print (every layer at its curve's minimum).

    Examples
    --------
    >>> bool(0.8 < clearest_print()[1] < 0.95)
    True
    """
    _, curves = print_curves()
    return projected(curves[:, :1])[:, 0]


@cache
def printer_lights() -> np.ndarray:
    """The three printer lights (factors on :func:`print_exposure`) that
    print the negative's full-drive white as a neutral of
    :data:`PRINT_WHITE_Y`: the print densities found by Newton's method on
    the projected XYZ, then each curve read backwards.

    Examples
    --------
    >>> bool(np.all(printer_lights() > 0))
    True
    """
    aim = PRINT_WHITE_Y * clearest_print()
    densities = np.full(3, 0.3)
    for _ in range(50):
        error = projected(densities[:, None])[:, 0] - aim
        jacobian = np.stack(
            [
                (projected((densities + step)[:, None])[:, 0] - aim - error) / 1e-4
                for step in np.eye(3) * 1e-4
            ],
            axis=1,
        )
        densities = densities - np.linalg.solve(jacobian, error)
        if np.abs(error).max() < 1e-7:
            break
    axis, curves = print_curves()
    log_h = np.array([np.interp(densities[j], curves[j], axis) for j in range(3)])
    white = physics.reference_exposures("V16") * 10.0**physics.NEGATIVE_WHITE_LOG_EXPOSURE
    unlit = print_exposure(negative_densities(white[:, None], "V16"))[:, 0]
    result: np.ndarray = 10.0**log_h / unlit
    return result


def print_densities(negative: np.ndarray) -> np.ndarray:
    """Status A density ``(3, ...)`` of the print made from ``negative``.

    Examples
    --------
    >>> _, curves = negative_curves()
    >>> print_densities(curves[:, :1]).round(1).ravel().tolist()  # clear negative
    [4.0, 4.0, 4.0]
    """
    exposure = print_exposure(negative) * printer_lights().reshape(
        (3,) + (1,) * (negative.ndim - 1)
    )
    log_h = np.log10(np.maximum(exposure, 1e-30))
    axis, curves = print_curves()
    return np.stack([np.interp(log_h[layer], axis, curves[layer]) for layer in range(3)])


def projected_frame(prints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A print frame ``(3, height, width)`` on the screen: XYZ ``(height,
    width, 3)`` scaled so that the clearest print has Y = 1, and that
    print's XYZ, the white the eye adapts to.

    Examples
    --------
    >>> _, curves = print_curves()
    >>> xyz, white = projected_frame(np.broadcast_to(curves[:, :1, None], (3, 2, 2)))
    >>> xyz.shape, float(white[1]), bool(np.allclose(xyz[0, 0], white))
    ((2, 2, 3), 1.0, True)
    """
    clearest = clearest_print()
    xyz = np.moveaxis(projected(prints), 0, -1) / clearest[1]
    return xyz, clearest / clearest[1]


def flat_patch_latent(codes: np.ndarray, film: str) -> np.ndarray:
    """The latent image ``(3, ...)`` of flat patches of code values ``(..., 3)``
    exposed as a shoot exposes them: each channel shown as grey on the CRT at
    its default settings, through its filter for ``film``'s time.

    Examples
    --------
    >>> flat_patch_latent(np.zeros((1, 3)), "V16").ravel().tolist()
    [0.0, 0.0, 0.0]
    """
    exposure_ms = FILMS[film].exposure_ms
    light = np.power(np.asarray(codes, dtype=float) / 255.0, physics.CRT_GAMMA)
    latent = np.zeros((3, *light.shape[:-1]))
    for position, channel in ((1, "red"), (2, "green"), (3, "blue")):
        seconds = exposure_ms[channel] / 1000
        rates = physics.film_layer_response(position, film) * seconds
        rates = rates * physics.film_reciprocity_factor(seconds, film)
        latent += rates.reshape((3,) + (1,) * (light.ndim - 1)) * light[..., position - 1]
    return latent


def flat_patch_xyz(codes: np.ndarray, film: str) -> np.ndarray:
    """XYZ ``(..., 3)`` on the screen of flat patches of code values
    ``(..., 3)`` shot on ``film``, developed without grain, printed and
    projected (the clearest print at Y = 1): the recorder's response with the
    laboratory, for its display profile.

    Examples
    --------
    >>> white, grey = flat_patch_xyz(np.array([[255.0] * 3, [160.0] * 3]), "V16")
    >>> round(float(white[1]), 3), bool(0.2 < grey[1] < 0.3)
    (0.6, True)
    """
    negative = negative_densities(flat_patch_latent(codes, film), film)
    xyz, _ = projected_frame(print_densities(negative).reshape(3, 1, -1))
    result: np.ndarray = xyz.reshape(*np.shape(codes)[:-1], 3)
    return result
