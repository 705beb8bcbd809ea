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

from dataclasses import dataclass

import numpy as np

from portray.display.gamut import map_gamut
from portray.display.profile import DeviceProfile
from portray.display.transfer import (
    code_thresholds,
    decode_channels,
    encode_channels,
    quantize,
)

EQUAL_ENERGY_WHITE = np.array([1.0, 1.0, 1.0])


@dataclass(frozen=True)
class DisplayOptions:
    """How colours the device cannot show are handled (see
    :mod:`portray.display.gamut`)."""

    gamut: str = "desaturate"
    highlights: str = "desaturate"

    def describe(self) -> str:
        return f"gamut {self.gamut}, highlights {self.highlights}"


def xyz_to_device_linear(
    xyz: np.ndarray,
    profile: DeviceProfile,
    scene_white: np.ndarray = EQUAL_ENERGY_WHITE,
    options: DisplayOptions = DisplayOptions(),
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
    options: DisplayOptions = DisplayOptions(),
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
        if profile.table_size:
            return quantize(_table_codes(part, profile, scene_white, options), bits)
        return _direct_codes(part, profile, scene_white, options, bits)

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


def _direct_codes(
    xyz: np.ndarray,
    profile: DeviceProfile,
    scene_white: np.ndarray,
    options: DisplayOptions,
    bits: int,
) -> np.ndarray:
    """What ``quantize(encode_channels(xyz_to_device_linear(...)), bits)``
    gives, bit for bit, from ``portray._core.device_codes``: the same
    arithmetic in one pass, and each curve's inverse as a search among the
    linear values where its codes begin. spotlit's 512 x 512 render takes
    7 ms against 44 ms in 8 bits (most of them the power function) and
    12 ms against 52 ms in 16; the same picture tiled to 4096 x 4096, 0.46 s
    and 0.66 s against 3.2 s and 3.1 s."""
    from portray import _core
    from portray.display.gamut import check_methods

    check_methods(options.gamut, options.highlights)
    values = np.ascontiguousarray(xyz, dtype=np.float32 if xyz.dtype == np.float32 else float)
    matrix = profile.xyz_to_device_matrix(scene_white)
    codes = _core.device_codes(
        values.tobytes(),
        values.itemsize,
        [float(value) for value in matrix.ravel()],
        [float(value) for value in profile.rgb_to_xyz_matrix()[1]],
        options.gamut,
        options.highlights,
        [code_thresholds(transfer, bits).tobytes() for transfer in profile.transfers],
        bits,
    )
    dtype = np.uint8 if bits <= 8 else np.uint16
    return np.frombuffer(codes, dtype=dtype).reshape(values.shape)


def _table_codes(
    xyz: np.ndarray, profile: DeviceProfile, scene_white: np.ndarray, options: DisplayOptions
) -> np.ndarray:
    """For a table device: the codes whose table XYZ is the colour adapted
    to the device white, with black-point compensation onto the table's
    own black. The table is its own gamut: colours it cannot show end on
    its boundary; colours brighter than white are scaled down to white's
    luminance first (their chromaticity kept)."""
    from portray.display.colorimetry import bradford_adaptation
    from portray.display.table import inverse, table_values

    values = table_values(profile.table_size, profile.table_xyz)
    black = values[0, 0, 0]
    adapted = np.asarray(xyz, dtype=float) @ bradford_adaptation(scene_white, profile.white_xyz).T
    luminance = adapted[..., 1:2]
    adapted = np.where(luminance > 1.0, adapted / np.maximum(luminance, 1e-12), adapted)
    wanted = black + (1.0 - black[1]) * np.maximum(adapted, 0.0)
    start = encode_channels(
        np.clip(adapted @ np.linalg.inv(profile.rgb_to_xyz_matrix()).T, 0.0, 1.0), profile
    )
    return inverse(wanted, values, start)


def device_codes_to_linear(codes: np.ndarray, profile: DeviceProfile, bits: int) -> np.ndarray:
    """Relative linear light per channel of integer code values (black
    level not included: 0 at code 0)."""
    scaled = np.asarray(codes, dtype=float) / ((1 << bits) - 1)
    return decode_channels(scaled, profile)


def device_codes_to_xyz(
    codes: np.ndarray,
    profile: DeviceProfile,
    bits: int,
    scene_white: np.ndarray | None = EQUAL_ENERGY_WHITE,
) -> np.ndarray:
    """The XYZ a device shows for integer code values, black level
    included (device white has Y = 1), adapted back to ``scene_white``
    when given (``None`` leaves it relative to the device white)."""
    if profile.table_size:
        from portray.display.table import forward, table_values

        scaled = np.asarray(codes, dtype=float) / ((1 << bits) - 1)
        xyz = forward(scaled, table_values(profile.table_size, profile.table_xyz))
    else:
        light = device_codes_to_linear(codes, profile, bits)
        black = profile.black_level
        emitted = black + (1.0 - black) * light
        xyz = emitted @ profile.rgb_to_xyz_matrix().T
    if scene_white is None:
        return np.asarray(xyz)
    back = np.linalg.inv(profile.xyz_to_device_matrix(scene_white)) @ np.linalg.inv(
        profile.rgb_to_xyz_matrix()
    )
    result: np.ndarray = xyz @ back.T
    return result
