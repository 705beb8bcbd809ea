"""A simulated camera with known spectral sensitivities photographing
things on a light box: raw RGB is the sum over wavelength of light box x
transmittance (or reflectance) x sensitivity, times the exposure and the
white-balance gains; the picture then goes through the view's geometry
and optics (:mod:`calibration.sim.photo`) and is delivered as 16-bit
linear or 8-bit gamma-encoded (a JPEG-like camera rendering)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from calibration import spectra
from calibration.sim.photo import View, photograph


@dataclass(frozen=True)
class Camera:
    """``exposure`` scales raw values so that the light box alone reaches
    this share of full scale; ``gains`` white-balance the channels (``None``:
    balanced on the light box)."""

    exposure: float = 0.8
    gains: tuple[float, float, float] | None = None
    view: View = field(default_factory=View)

    def raw(self, spectral: np.ndarray) -> np.ndarray:
        """Camera RGB of transmittances/reflectances ``(..., 81)``."""
        weights = spectra.camera_sensitivities() * spectra.light_box()
        white = weights.sum(axis=1)
        gains = np.array(self.gains) if self.gains is not None else white[1] / white
        result: np.ndarray = (spectral @ weights.T) * gains * (self.exposure / white[1])
        return result

    def shoot(self, rgb_image: np.ndarray, encoding: str = "linear16") -> np.ndarray:
        """The photograph of a flat ``(side, side, 3)`` camera-RGB picture:
        float in [0, 1] (``linear16`` rounded to 16 bits, ``srgb8`` encoded
        and rounded to 8 bits, then decoded back to linear for measuring)."""
        image = np.clip(photograph(rgb_image, self.view), 0.0, 1.0)
        if encoding == "linear16":
            result: np.ndarray = np.round(image * 65535) / 65535
            return result
        if encoding == "srgb8":
            encoded = np.where(
                image <= 0.0031308, 12.92 * image, 1.055 * image ** (1 / 2.4) - 0.055
            )
            codes = np.round(encoded * 255) / 255
            decoded: np.ndarray = np.where(
                codes <= 0.04045, codes / 12.92, ((codes + 0.055) / 1.055) ** 2.4
            )
            return decoded
        raise ValueError(f"encoding {encoding!r}: expected linear16 or srgb8")


def colorchecker_chart(patch: int = 60, gap: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A ColorChecker laid out as the real chart (6 x 4 patches on black)
    in camera-independent form: ``(h, w, 81)`` would be large, so it
    returns a patch-index image (-1 for the black surround) and the ``(24,
    81)`` reflectances."""
    _, reflectances = spectra.colorchecker()
    width, height = 6 * patch + 7 * gap, 4 * patch + 5 * gap
    index = np.full((height, width), -1, dtype=np.int64)
    for number in range(24):
        row, column = divmod(number, 6)
        y, x = gap + row * (patch + gap), gap + column * (patch + gap)
        index[y : y + patch, x : x + patch] = number
    return index, reflectances


def photograph_colorchecker(camera: Camera, side: int = 512) -> np.ndarray:
    """The camera's photograph of a ColorChecker on the light box, the
    chart centred on a mid-grey card of ``side`` pixels."""
    index, reflectances = colorchecker_chart()
    card = np.full((side, side, 3), 0.0)
    card[...] = camera.raw(np.full(len(spectra.WAVELENGTHS), 0.18))
    surround = camera.raw(np.full(len(spectra.WAVELENGTHS), 0.03))
    patches = camera.raw(reflectances)
    height, width = index.shape
    top, left = (side - height) // 2, (side - width) // 2
    region = card[top : top + height, left : left + width]
    region[index < 0] = surround
    region[index >= 0] = patches[index[index >= 0]]
    return camera.shoot(card)
