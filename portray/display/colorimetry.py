"""Matrices between CIE XYZ and a device's linear RGB, and chromatic
adaptation by the Bradford transform.

These are the standard constructions (the normalised primary matrix of
SMPTE RP 177; von Kries scaling in the Bradford cone space, as
colour-science's ``matrix_chromatic_adaptation_VonKries``), written with
numpy alone so that the command line does not pay colour-science's import
time; the tests check them against colour-science.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

BRADFORD = np.array(
    [
        [0.8951, 0.2664, -0.1614],
        [-0.7502, 1.7135, 0.0367],
        [0.0389, -0.0685, 1.0296],
    ]
)


def xy_to_xyz(xy: tuple[float, float] | np.ndarray) -> np.ndarray:
    """XYZ with Y = 1 of a chromaticity."""
    x, y = float(xy[0]), float(xy[1])
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


def rgb_to_xyz_matrix(
    primaries: Sequence[tuple[float, float]], white: tuple[float, float]
) -> np.ndarray:
    """The matrix from a device's linear RGB to XYZ, for its ``primaries``'
    chromaticities (red, green, blue) and its ``white``'s: each primary at
    the strength that makes RGB = (1, 1, 1) the white with Y = 1.

    Raises ``numpy.linalg.LinAlgError`` for collinear primaries.
    """
    columns = np.column_stack([xy_to_xyz(primary) for primary in primaries])
    strengths = np.linalg.solve(columns, xy_to_xyz(white))
    if np.any(strengths <= 0):
        raise np.linalg.LinAlgError("the white lies outside the primaries' triangle")
    matrix: np.ndarray = columns * strengths
    return matrix


def bradford_adaptation(source_white: np.ndarray, target_white: np.ndarray) -> np.ndarray:
    """The matrix that adapts XYZ seen under ``source_white`` to
    ``target_white`` (both XYZ), by von Kries scaling of Bradford cones."""
    source = BRADFORD @ np.asarray(source_white, dtype=float)
    target = BRADFORD @ np.asarray(target_white, dtype=float)
    matrix: np.ndarray = np.linalg.inv(BRADFORD) @ np.diag(target / source) @ BRADFORD
    return matrix


def xyz_to_device_matrix(
    primaries: Sequence[tuple[float, float]],
    white: tuple[float, float],
    scene_white: np.ndarray,
) -> np.ndarray:
    """From scene XYZ (white ``scene_white``, Y = 1) to the linear RGB of a
    device of ``primaries`` and ``white`` (chromaticities), adapting the
    scene white to the device white."""
    adaptation = bradford_adaptation(scene_white, xy_to_xyz(white))
    matrix: np.ndarray = np.linalg.inv(rgb_to_xyz_matrix(primaries, white)) @ adaptation
    return matrix


def chromaticity_of_spectrum(
    wavelengths_nm: np.ndarray, values: np.ndarray
) -> tuple[tuple[float, float], np.ndarray]:
    """xy and XYZ (arbitrary scale) of an emission spectrum, by the CIE
    1931 2-degree matching functions at 1 nm over 380-780 nm; the
    spectrum is interpolated linearly and is zero outside its range."""
    from portray.spectral import _table

    table = _table()
    grid = table[:, 0]
    emission = np.interp(grid, wavelengths_nm, values, left=0.0, right=0.0)
    xyz = table[:, 1:4].T @ emission
    total = xyz.sum()
    if total <= 0:
        raise ValueError("the spectrum has no visible light")
    return (float(xyz[0] / total), float(xyz[1] / total)), xyz
