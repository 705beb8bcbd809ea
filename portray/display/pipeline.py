"""The display pipeline: scene CIE XYZ to the code values a device needs,
and back to the light the device then emits.

1. Bradford adaptation from the scene white (illuminant E for portray's
   renders) to the device white, and the profile's 3 x 3 matrix to linear
   device RGB (:mod:`portray.display.colorimetry`);
2. gamut and luminance mapping into [0, 1] (:mod:`portray.display.gamut`);
3. black-point compensation: scene black goes to the device's black
   level and white to white, so the relative light asked of the curve is
   the mapped value itself;
4. encoding through the inverse transfer curve of each channel, and
   rounding to the device's code values.
"""

from __future__ import annotations

import numpy as np

from portray.display.gamut import DEFAULT_OPTIONS, DisplayOptions, map_gamut
from portray.display.profile import DeviceProfile
from portray.display.transfer import decode_channels, dequantize

EQUAL_ENERGY_WHITE = np.array([1.0, 1.0, 1.0])


def xyz_to_device_linear(
    xyz: np.ndarray,
    profile: DeviceProfile,
    scene_white: np.ndarray = EQUAL_ENERGY_WHITE,
    options: DisplayOptions = DEFAULT_OPTIONS,
) -> np.ndarray:
    """Linear device RGB in [0, 1] of scene XYZ, gamut mapped."""
    matrix = profile.xyz_to_device_matrix(scene_white)
    rgb = apply_matrix(matrix, np.asarray(xyz, dtype=float))
    weights = profile.rgb_to_xyz_matrix()[1]
    return map_gamut(rgb, weights, options.gamut, options.highlights)


def apply_matrix(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values @ matrix.T`` for ``(..., 3)`` values, each row summed in
    order without fused multiply-adds, as ``portray._core.device_codes``
    sums it (a BLAS product may round differently)."""
    columns = [values[..., index : index + 1] for index in range(3)]
    result: np.ndarray = (
        columns[0] * matrix[:, 0] + columns[1] * matrix[:, 1] + columns[2] * matrix[:, 2]
    )
    return result


# Pixels converted at a time: a 4096 x 4096 picture in 16 pieces.
CHUNK_PIXELS = 1 << 20


def xyz_to_device_codes(
    xyz: np.ndarray,
    profile: DeviceProfile,
    scene_white: np.ndarray = EQUAL_ENERGY_WHITE,
    options: DisplayOptions = DEFAULT_OPTIONS,
    bits: int | None = None,
) -> np.ndarray:
    """The integer code values (``bits``, default the profile's) that show
    scene XYZ on the device.

    Examples
    --------
    >>> import numpy as np
    >>> from portray.display import load_profile, xyz_to_device_codes
    >>> xyz_to_device_codes(np.array([[1.0, 1.0, 1.0]]), load_profile("srgb")).tolist()
    [[255, 255, 255]]
    """
    bits = bits or profile.bits

    def codes_of(part: np.ndarray) -> np.ndarray:
        return profile.device_codes(part, scene_white, options, bits)

    xyz = np.asarray(xyz)
    if xyz.size <= 3 * CHUNK_PIXELS:
        return codes_of(xyz)
    # Every step is per pixel: a big picture goes through in pieces, so
    # that its float64 intermediates never exist for all of it at once.
    flat = xyz.reshape(-1, 3)
    result = np.empty(flat.shape, dtype=np.uint8 if bits <= 8 else np.uint16)
    for start in range(0, len(flat), CHUNK_PIXELS):
        result[start : start + CHUNK_PIXELS] = codes_of(flat[start : start + CHUNK_PIXELS])
    return result.reshape(xyz.shape)


def device_codes_to_linear(codes: np.ndarray, profile: DeviceProfile, bits: int) -> np.ndarray:
    """Relative linear light per channel of integer code values (black
    level not included: 0 at code 0)."""
    return decode_channels(dequantize(codes, bits), profile.transfers)


def device_codes_to_xyz(
    codes: np.ndarray,
    profile: DeviceProfile,
    bits: int,
    scene_white: np.ndarray | None = EQUAL_ENERGY_WHITE,
) -> np.ndarray:
    """The XYZ a device shows for integer code values, black level
    included (device white has Y = 1), adapted back to ``scene_white``
    when given (``None`` leaves it relative to the device white)."""
    xyz = profile.shown_xyz(dequantize(codes, bits))
    if scene_white is None:
        return np.asarray(xyz)
    back = np.linalg.inv(profile.xyz_to_device_matrix(scene_white)) @ np.linalg.inv(
        profile.rgb_to_xyz_matrix()
    )
    result: np.ndarray = xyz @ back.T
    return result
