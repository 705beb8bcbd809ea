"""A camera's tone curve: how an 8-bit photograph's codes encode linear
camera RGB, estimated from the ColorChecker's grey row rather than
assumed to be sRGB.

Camera JPEG engines start from sRGB's curve and then change it: a gamma
tweak, an S-shaped contrast curve. The family here is exactly that,

    code = S(srgb_encode(L) ** gamma),  S(x) = x + contrast * (3x^2 - 2x^3 - x),

which is sRGB at ``gamma = 1, contrast = 0``, monotone for ``-2 <
contrast < 1``, and maps 0 to 0 and 1 to 1. The six greys of the chart
(white 9.5 to black 2) fix it: their linear camera values are known up to
one exposure per channel, from their reflectances and a typical camera's
sensitivities (the greys are neutral, so which camera matters little).
sRGB is kept unless the greys say otherwise, beyond what an 8-bit
photograph's codes can tell apart (:data:`DISTINGUISHABLE`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

# The ColorChecker's grey row in the chart's order (patches 19-24).
GREY_PATCHES = tuple(range(18, 24))
# A fitted curve replaces sRGB only when sRGB misses the greys by more
# than this (rms, in codes; JPEG's own error on a patch mean is a few
# tenths of a code) and the fitted one does better by half.
DISTINGUISHABLE = 0.3
# The fitted curve must reach the greys this well (rms, codes) to be used.
FIT_LIMIT = 2.0
_GAMMA_RANGE = (0.5, 2.0)
_CONTRAST_RANGE = (-0.9, 0.9)


def srgb_encode(values: np.ndarray) -> np.ndarray:
    values = np.clip(values, 0.0, 1.0)
    result: np.ndarray = np.where(
        values <= 0.0031308, 12.92 * values, 1.055 * values ** (1 / 2.4) - 0.055
    )
    return result


def srgb_decode(values: np.ndarray) -> np.ndarray:
    result: np.ndarray = np.where(
        values <= 0.04045, values / 12.92, ((values + 0.055) / 1.055) ** 2.4
    )
    return result


@dataclass(frozen=True)
class ToneCurve:
    """A member of the family; ``residual`` is how well it met the greys
    it was estimated from (rms, in codes; 0 when assumed).

    >>> curve = ToneCurve(gamma=0.95, contrast=0.2)
    >>> codes = curve.encode(np.array([0.0, 0.18, 1.0]))
    >>> np.round(curve.linear(codes), 6).tolist()
    [0.0, 0.18, 1.0]
    >>> SRGB.describe()
    'sRGB'
    """

    gamma: float = 1.0
    contrast: float = 0.0
    residual: float = 0.0

    @property
    def is_srgb(self) -> bool:
        return self.gamma == 1.0 and self.contrast == 0.0

    def describe(self) -> str:
        if self.is_srgb:
            return "sRGB"
        return f"sRGB ** {self.gamma:.3f} with contrast {self.contrast:+.3f}"

    def encode(self, linear: np.ndarray) -> np.ndarray:
        """Codes in [0, 1] of linear values."""
        encoded = srgb_encode(np.asarray(linear, dtype=float)) ** self.gamma
        result: np.ndarray = encoded + self.contrast * (3 * encoded**2 - 2 * encoded**3 - encoded)
        return result

    @cached_property
    def _inverse(self) -> tuple[np.ndarray, np.ndarray]:
        # S is monotone: tabulate it finely and interpolate backwards.
        x = np.linspace(0.0, 1.0, 8193)
        return x + self.contrast * (3 * x**2 - 2 * x**3 - x), x

    def linear(self, codes: np.ndarray) -> np.ndarray:
        """Linear values of codes in [0, 1] (fractions of a code allowed)."""
        codes = np.asarray(codes)
        if self.is_srgb:
            return srgb_decode(codes)
        forward, x = self._inverse
        encoded = np.interp(np.clip(codes, 0.0, 1.0), forward, x) ** (1 / self.gamma)
        result: np.ndarray = srgb_decode(encoded).astype(codes.dtype, copy=False)
        return result

    def code_step(self, level: np.ndarray) -> np.ndarray:
        """The linear size of one 8-bit code at linear ``level``."""
        level = np.asarray(level, dtype=float)
        codes = self.encode(level)
        result: np.ndarray = self.linear(np.minimum(codes + 1 / 255, 1.0)) - self.linear(
            np.maximum(codes - 1 / 255, 0.0)
        )
        return result / 2


SRGB = ToneCurve()


def grey_row_linear() -> np.ndarray:
    """``(6, 3)``: the grey row's linear camera RGB on the light box, each
    channel relative to its white patch (a typical camera's sensitivities,
    :func:`calibration.spectra.camera_sensitivities`)."""
    from calibration import spectra

    _, reflectances = spectra.colorchecker()
    weights = spectra.camera_sensitivities() * spectra.light_box()
    greys = reflectances[list(GREY_PATCHES)] @ weights.T
    result: np.ndarray = greys / greys[0]
    return result


def estimate_tone_curve(grey_codes: np.ndarray) -> ToneCurve:
    """The camera's curve from its grey row's mean codes ``(6, 3)`` (in
    [0, 1], white first): sRGB when sRGB fits them to within what the
    codes can tell (:data:`DISTINGUISHABLE`), else the family's member
    that fits best; ``residual`` says how well.

    >>> truth = ToneCurve(gamma=1.06, contrast=0.3)
    >>> codes = truth.encode(0.7 * grey_row_linear())
    >>> found = estimate_tone_curve(np.round(codes * 255) / 255)
    >>> round(found.gamma, 1), round(found.contrast, 1), found.residual < 0.5
    (1.1, 0.3, True)
    >>> estimate_tone_curve(SRGB.encode(0.7 * grey_row_linear())).describe()
    'sRGB'
    """
    from scipy.optimize import least_squares

    grey_codes = np.asarray(grey_codes, dtype=float)
    relative = grey_row_linear()

    def misses(curve: ToneCurve, exposures: np.ndarray) -> np.ndarray:
        result: np.ndarray = (curve.encode(relative * exposures) - grey_codes).ravel() * 255
        return result

    def fitted(free_curve: bool) -> tuple[ToneCurve, float]:
        start_exposure = np.clip(srgb_decode(grey_codes[0]), 1e-3, 1.0)

        def errors(parameters: np.ndarray) -> np.ndarray:
            gamma, contrast = (parameters[3], parameters[4]) if free_curve else (1.0, 0.0)
            return misses(ToneCurve(gamma, contrast), parameters[:3])

        start = np.concatenate([start_exposure, [1.0, 0.0] if free_curve else []])
        low = [1e-4] * 3 + ([_GAMMA_RANGE[0], _CONTRAST_RANGE[0]] if free_curve else [])
        high = [4.0] * 3 + ([_GAMMA_RANGE[1], _CONTRAST_RANGE[1]] if free_curve else [])
        solution = least_squares(errors, start, bounds=(low, high)).x
        rms = float(np.sqrt(np.mean(errors(solution) ** 2)))
        if not free_curve:
            return ToneCurve(residual=rms), rms
        return ToneCurve(float(solution[3]), float(solution[4]), rms), rms

    srgb, srgb_rms = fitted(False)
    if srgb_rms <= DISTINGUISHABLE:
        return srgb
    curve, rms = fitted(True)
    return curve if rms < 0.5 * srgb_rms else srgb
