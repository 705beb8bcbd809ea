"""The sRGB preview of an XYZ render: Bradford adaptation from the scene
white (illuminant E) to D65, the IEC 61966-2-1 matrix, clipping, and the
sRGB transfer function. The full display pipeline (gamut mapping, device
profiles) is :mod:`portray.display`'s job; this is the quick look.
"""

from __future__ import annotations

import numpy as np

BRADFORD = np.array(
    [
        [0.8951, 0.2664, -0.1614],
        [-0.7502, 1.7135, 0.0367],
        [0.0389, -0.0685, 1.0296],
    ]
)
D65_XYZ = np.array([0.95047, 1.0, 1.08883])
XYZ_TO_SRGB = np.array(
    [
        [3.2406, -1.5372, -0.4986],
        [-0.9689, 1.8758, 0.0415],
        [0.0557, -0.2040, 1.0570],
    ]
)


def bradford_matrix(source_white: np.ndarray, target_white: np.ndarray = D65_XYZ) -> np.ndarray:
    """The von Kries-type adaptation in the Bradford cone space."""
    source_cone = BRADFORD @ np.asarray(source_white, dtype=float)
    target_cone = BRADFORD @ np.asarray(target_white, dtype=float)
    matrix: np.ndarray = np.linalg.inv(BRADFORD) @ np.diag(target_cone / source_cone) @ BRADFORD
    return matrix


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) on values in [0, 1]."""
    return np.where(
        linear <= 0.0031308,
        12.92 * linear,
        1.055 * np.power(np.maximum(linear, 0.0031308), 1 / 2.4) - 0.055,
    )


def xyz_to_srgb_linear(xyz: np.ndarray, white: np.ndarray) -> np.ndarray:
    """Linear sRGB (unclipped) of XYZ whose white is ``white``."""
    matrix = XYZ_TO_SRGB @ bradford_matrix(white)
    linear: np.ndarray = np.asarray(xyz, dtype=float) @ matrix.T
    return linear


def srgb_preview(xyz: np.ndarray, white: np.ndarray) -> np.ndarray:
    """8-bit sRGB of an XYZ image: adapt, convert, clip, encode."""
    linear = np.clip(xyz_to_srgb_linear(xyz, white), 0.0, 1.0)
    return np.round(srgb_encode(linear) * 255.0).astype(np.uint8)
