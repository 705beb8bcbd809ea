"""Bringing colours into a device's range.

Chromaticity: the report's method (section 2.2). A colour outside the
triangle of the primaries (some linear RGB component negative) moves on
the straight line toward the white point in the chromaticity diagram,
keeping its dominant wavelength and its luminance, until it reaches the
triangle's edge. In linear RGB this is mixing with the grey of the same
luminance: ``rgb + s (Y - rgb)`` with the least ``s`` that makes every
component non-negative.

Luminance: a colour whose largest component is above the white's (1) is
brighter than the device can show. The default, ``desaturate``, moves it
toward white at constant luminance until it fits, and turns it white when
its luminance itself is above white's: over-exposed highlights burn out
to white keeping their hue as long as they can, as on film. ``scale``
divides by the largest component (hue and saturation kept, the highlight
darkened), and ``clip`` clips each channel (hue shifts: the 1980s way).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GAMUT_METHODS = ("desaturate", "clip")
HIGHLIGHT_METHODS = ("desaturate", "scale", "clip")


def luminance_of(rgb: np.ndarray, luminance_weights: np.ndarray) -> np.ndarray:
    """``rgb @ luminance_weights``, summed in channel order without fused
    multiply-adds, as ``portray._core.device_codes`` sums it."""
    weights = np.asarray(luminance_weights, dtype=float)
    result: np.ndarray = (
        rgb[..., 0] * weights[0] + rgb[..., 1] * weights[1] + rgb[..., 2] * weights[2]
    )
    return result


def desaturate_into_triangle(rgb: np.ndarray, luminance_weights: np.ndarray) -> np.ndarray:
    """Moves colours with a negative component toward the grey of equal
    luminance until none is negative; colours of zero or negative
    luminance become black, and colours with no negative component stay
    as they are. ``luminance_weights`` is the Y row of the
    device's RGB-to-XYZ matrix (it sums to 1)."""
    rgb = np.asarray(rgb, dtype=float)
    grey = luminance_of(rgb, luminance_weights)[..., None]
    # Where the luminance is not positive the quotients are meaningless
    # (0/0, negative); those colours become black below.
    with np.errstate(all="ignore"):
        needed = np.where(rgb < 0, -rgb / (grey - rgb), 0.0)
        amount = np.max(needed, axis=-1, keepdims=True)
        moved = rgb + amount * (grey - rgb)
    # A colour with no negative component stays as it is, even where its
    # luminance underflows to 0 (a component of 5e-324).
    result = np.where((grey > 0) | (amount == 0), moved, 0.0)
    # Round-off may leave -1e-17 where a component was brought to zero.
    return np.maximum(result, 0.0)


def desaturate_highlights(rgb: np.ndarray, luminance_weights: np.ndarray) -> np.ndarray:
    """Moves colours with a component above 1 toward the grey of equal
    luminance until none is; colours brighter than white become white.
    Expects no negative components."""
    rgb = np.asarray(rgb, dtype=float)
    grey = luminance_of(rgb, luminance_weights)[..., None]
    # Where the luminance is at or above white the quotients can be 0/0;
    # those colours become white below.
    with np.errstate(all="ignore"):
        needed = np.where(rgb > 1.0, (rgb - 1.0) / (rgb - grey), 0.0)
        amount = np.max(needed, axis=-1, keepdims=True)
        moved = rgb + amount * (grey - rgb)
    result = np.where(grey >= 1.0, 1.0, moved)
    return np.minimum(result, 1.0)


def scale_highlights(rgb: np.ndarray) -> np.ndarray:
    """Divides colours whose largest component is above 1 by it."""
    rgb = np.asarray(rgb, dtype=float)
    largest = np.max(rgb, axis=-1, keepdims=True)
    return np.where(largest > 1.0, rgb / np.maximum(largest, 1.0), rgb)


@dataclass(frozen=True)
class DisplayOptions:
    """How colours the device cannot show are handled: the gamut and the
    highlight method, by name (``desaturate``, ``clip``; ``desaturate``,
    ``scale``, ``clip``)."""

    gamut: str = "desaturate"
    highlights: str = "desaturate"

    def describe(self) -> str:
        return f"gamut {self.gamut}, highlights {self.highlights}"


DEFAULT_OPTIONS = DisplayOptions()


def check_methods(gamut: str, highlights: str) -> None:
    """Refuses gamut and highlight methods that do not exist."""
    if gamut not in GAMUT_METHODS:
        raise ValueError(f"gamut method {gamut!r}: expected one of {', '.join(GAMUT_METHODS)}")
    if highlights not in HIGHLIGHT_METHODS:
        raise ValueError(
            f"highlight method {highlights!r}: expected one of {', '.join(HIGHLIGHT_METHODS)}"
        )


def map_gamut(
    rgb: np.ndarray,
    luminance_weights: np.ndarray,
    gamut: str = "desaturate",
    highlights: str = "desaturate",
) -> np.ndarray:
    """Linear device RGB into [0, 1]: chromaticity first, then luminance."""
    check_methods(gamut, highlights)
    rgb = np.nan_to_num(np.asarray(rgb, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)
    # Most colours fit: only those that do not are worked on.
    flat = rgb.reshape(-1, 3)
    outside = np.flatnonzero((flat < 0.0).any(axis=1) | (flat > 1.0).any(axis=1))
    if outside.size == 0:
        return rgb
    mapped = flat[outside]
    if gamut == "desaturate":
        mapped = desaturate_into_triangle(mapped, luminance_weights)
    else:
        mapped = np.maximum(mapped, 0.0)
    if highlights == "desaturate":
        mapped = desaturate_highlights(mapped, luminance_weights)
    elif highlights == "scale":
        mapped = scale_highlights(mapped)
    result = flat.copy()
    result[outside] = np.clip(mapped, 0.0, 1.0)
    shaped: np.ndarray = result.reshape(rgb.shape)
    return shaped
