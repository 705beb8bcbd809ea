"""The simulated camera's RAW photographs: linear camera RGB written as a
DNG the way a camera writes one, an RGGB Bayer mosaic of 14-bit
photosites above a black level, with the tags LibRaw reads a DNG by."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

BLACK_LEVEL = 512
WHITE_LEVEL = 16383  # 14 bits

# TIFF/DNG Orientation: how the stored (sensor's) picture is turned for
# display, as np.rot90 quarter turns counter-clockwise of the displayed
# picture that give the stored one.
_STORED_TURNS = {1: 0, 3: 2, 6: 1, 8: 3}


def bayer_mosaic(
    linear: np.ndarray, black: int = BLACK_LEVEL, white: int = WHITE_LEVEL
) -> np.ndarray:
    """The RGGB photosites ``(h, w)`` uint16 of linear camera RGB
    ``(h, w, 3)``: each photosite keeps its own colour's value, scaled from
    ``[0, 1]`` to ``[black, white]`` and rounded; more light than 1 stays at
    ``white``, as a saturated photosite does.

    Examples
    --------
    >>> import numpy as np
    >>> bayer_mosaic(np.full((2, 2, 3), [0.0, 0.5, 1.0])).tolist()
    [[512, 8448], [8448, 16383]]
    """
    linear = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    height, width = linear.shape[:2]
    ys, xs = np.mgrid[0:height, 0:width]
    # RGGB: red at even rows and columns, blue at odd ones, green between.
    channel = np.where(ys % 2 == 0, np.where(xs % 2 == 0, 0, 1), np.where(xs % 2 == 0, 1, 2))
    values = np.take_along_axis(linear, channel[..., None], axis=2)[..., 0]
    mosaic: np.ndarray = np.round(black + values * (white - black)).astype(np.uint16)
    return mosaic


@cache
def _simulated_color_matrix() -> tuple[tuple[float, ...], ...]:
    """The simulated camera's XYZ-to-camera matrix (DNG ColorMatrix1), fitted
    on the ColorChecker under the light box and scaled, as DNG asks, so that
    the light box's white gives a camera neutral whose largest value is 1.
    LibRaw reads a DNG's colours by it; read as camera RGB, nothing uses it."""
    from calibration import spectra
    from calibration.sim.camera import Camera

    _, reflectances = spectra.colorchecker()
    xyz = spectra.xyz_under_light_box(reflectances)
    rgb = Camera().raw(reflectances)
    matrix = np.linalg.lstsq(xyz, rgb, rcond=None)[0].T
    matrix /= (matrix @ spectra.light_box_white()).max()
    return tuple(tuple(float(v) for v in row) for row in matrix)


def _rationals(values: np.ndarray, denominator: int = 10000) -> tuple[int, ...]:
    """Signed rationals as TIFF stores them: numerator, denominator pairs."""
    pairs = [(round(float(v) * denominator), denominator) for v in np.ravel(values)]
    return tuple(n for pair in pairs for n in pair)


def write_dng(
    path: Path,
    linear: np.ndarray,
    orientation: int = 1,
    black: int = BLACK_LEVEL,
    white: int = WHITE_LEVEL,
) -> None:
    """Writes linear ``[0, 1]`` camera RGB ``(h, w, 3)``, as displayed, as
    a camera's DNG: the sensor's RGGB mosaic (:func:`bayer_mosaic`), stored
    turned as the sensor saw it when ``orientation`` (TIFF's 1, 3, 6 or 8)
    says the camera was held turned.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> folder = Path(tempfile.mkdtemp())
    >>> write_dng(folder / "flat.dng", np.full((4, 6, 3), 0.5))
    >>> (folder / "flat.dng").read_bytes()[:4]
    b'II*\\x00'
    """
    import tifffile

    if orientation not in _STORED_TURNS:
        raise ValueError(f"orientation {orientation}: expected one of 1, 3, 6, 8")
    stored = np.rot90(np.asarray(linear), _STORED_TURNS[orientation])
    mosaic = bayer_mosaic(stored, black, white)
    matrix = np.array(_simulated_color_matrix())
    short, long_, ascii_, srational, byte = 3, 4, 2, 10, 1
    tags = [
        (271, ascii_, 0, "portray", True),  # Make
        (272, ascii_, 0, "simulated camera", True),  # Model
        (274, short, 1, orientation, True),  # Orientation
        (33421, short, 2, (2, 2), True),  # CFARepeatPatternDim
        (33422, byte, 4, (0, 1, 1, 2), True),  # CFAPattern: RGGB
        (50706, byte, 4, (1, 4, 0, 0), True),  # DNGVersion
        (50707, byte, 4, (1, 1, 0, 0), True),  # DNGBackwardVersion
        (50708, ascii_, 0, "portray simulated camera", True),  # UniqueCameraModel
        (50710, byte, 3, (0, 1, 2), True),  # CFAPlaneColor
        (50711, short, 1, 1, True),  # CFALayout: rectangular
        (50714, long_, 1, black, True),  # BlackLevel
        (50717, long_, 1, white, True),  # WhiteLevel
        (50721, srational, 9, _rationals(matrix), True),  # ColorMatrix1
        (50778, short, 1, 23, True),  # CalibrationIlluminant1: D50, the light box
    ]
    tifffile.imwrite(
        path,
        mosaic,
        photometric=tifffile.PHOTOMETRIC.CFA,
        compression=None,
        metadata=None,
        software=False,
        extratags=tags,
    )
