"""Device profiles as a 3-D table: the XYZ a device shows for a grid of
code values, for devices no shaper-and-matrix model describes (film, whose
dyes are subtractive and whose layers cross-talk; see
bench/calibration_model_forms.py). Forward by trilinear interpolation;
inverse by damped Gauss-Newton steps on the interpolated table in cube-root
XYZ (``portray_core::images::table_inverse``), started from the profile's
approximate shaper-and-matrix answer and, where that does not end on the
colour, from the nearest colour of a fine grid of the table as well."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from portray.display.gamut import DisplayOptions, check_methods
from portray.display.profile import DeviceProfile
from portray.display.shaper_matrix import ShaperMatrixProfile
from portray.display.transfer import encode_channels, quantize


def table_values(size: int, flat: tuple[float, ...]) -> np.ndarray:
    """``(size, size, size, 3)`` XYZ; index order red, green, blue."""
    return np.asarray(flat, dtype=float).reshape(size, size, size, 3)


def forward(codes: np.ndarray, values: np.ndarray) -> np.ndarray:
    """XYZ of code values in [0, 1] (``(..., 3)``), trilinear in the table."""
    size = values.shape[0]
    position = np.clip(np.asarray(codes, dtype=float), 0.0, 1.0) * (size - 1)
    low = np.minimum(np.floor(position).astype(np.int64), size - 2)
    fraction = position - low
    result = np.zeros((*position.shape[:-1], 3))
    for corner in range(8):
        offsets = [(corner >> axis) & 1 for axis in (2, 1, 0)]
        weight = np.ones(position.shape[:-1])
        index = []
        for axis, offset in enumerate(offsets):
            weight = weight * (fraction[..., axis] if offset else 1.0 - fraction[..., axis])
            index.append(low[..., axis] + offset)
        result += weight[..., None] * values[index[0], index[1], index[2]]
    return result


SEARCH_SIDE = 33


def _search_grid(values: np.ndarray) -> tuple[np.ndarray, Any]:
    """Codes on a 33^3 grid and a k-d tree of their cube-root XYZ."""
    key = values.tobytes()
    cached = _SEARCH.get(key)
    if cached is None:
        from scipy.spatial import cKDTree

        steps = np.linspace(0.0, 1.0, SEARCH_SIDE)
        codes = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), -1).reshape(-1, 3)
        cached = (codes, cKDTree(np.cbrt(np.maximum(forward(codes, values), 0.0))))
        _SEARCH.clear()
        _SEARCH[key] = cached
    return cached


_SEARCH: dict[bytes, tuple[np.ndarray, Any]] = {}


# A squared cube-root XYZ residual below this is the colour itself.
EXACT = 1e-12


def inverse(xyz: np.ndarray, values: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Code values in [0, 1] whose XYZ is nearest ``xyz`` (``(..., 3)``),
    refined from ``start`` by damped Gauss-Newton steps; colours outside the
    table's gamut end on its boundary."""
    shape = np.shape(xyz)
    target = np.cbrt(np.maximum(np.asarray(xyz, dtype=float).reshape(-1, 3), 0.0))

    def residual_of(candidate: np.ndarray) -> np.ndarray:
        result: np.ndarray = np.cbrt(np.maximum(forward(candidate, values), 0.0)) - target
        return result

    def searched(starts: np.ndarray, wanted: np.ndarray) -> np.ndarray:
        from portray import _core

        found = _core.table_inverse(
            values.shape[0],
            np.ascontiguousarray(values, dtype=float).tobytes(),
            np.ascontiguousarray(wanted, dtype=float).tobytes(),
            np.ascontiguousarray(starts, dtype=float).tobytes(),
        )
        result: np.ndarray = np.frombuffer(found, dtype=float).reshape(-1, 3).copy()
        return result

    codes = searched(np.clip(np.asarray(start, dtype=float).reshape(-1, 3), 0.0, 1.0), target)
    error = (residual_of(codes) ** 2).sum(axis=1)
    # Where that search did not end on the colour (outside the gamut, or
    # in the wrong fold of a folded surface), search again from the nearest
    # of a fine grid of the table's colours if that is nearer, and keep the
    # better end.
    again = np.flatnonzero(error > EXACT)
    if len(again):
        fine_codes, tree = _search_grid(values)
        distance, nearest = tree.query(target[again])
        nearer = distance**2 < error[again]
        again, nearest = again[nearer], nearest[nearer]
        if len(again):
            other = searched(fine_codes[nearest], target[again])
            other_error = (
                (np.cbrt(np.maximum(forward(other, values), 0.0)) - target[again]) ** 2
            ).sum(axis=1)
            better = other_error < error[again]
            codes[again[better]] = other[better]
    result: np.ndarray = codes.reshape(shape)
    return result


# Halvings of the saturation a colour outside the table keeps (1/256 of it).
DESATURATION_STEPS = 8


def _error(codes: np.ndarray, xyz: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The squared cube-root XYZ distance from the table's colour at
    ``codes`` to ``xyz``, per colour (``(n, 3)`` both)."""
    shown = np.cbrt(np.maximum(forward(codes, values), 0.0))
    result: np.ndarray = ((shown - np.cbrt(np.maximum(xyz, 0.0))) ** 2).sum(axis=1)
    return result


def _desaturated(
    wanted: np.ndarray, grey: np.ndarray, codes: np.ndarray, values: np.ndarray
) -> np.ndarray:
    """``codes`` where the table shows ``wanted``; elsewhere the codes of
    the most saturated mix of ``grey`` and ``wanted`` it shows (found by
    halving the saturation), or ``codes`` where it cannot show even the grey."""
    shape = np.shape(codes)
    codes = np.array(codes, dtype=float).reshape(-1, 3)
    grey = np.broadcast_to(grey, np.shape(wanted)).reshape(-1, 3)
    wanted = np.asarray(wanted, dtype=float).reshape(-1, 3)
    outside = np.flatnonzero(_error(codes, wanted, values) > EXACT)
    if len(outside):
        found = inverse(grey[outside], values, codes[outside])
        shown = _error(found, grey[outside], values) <= EXACT
        outside, found = outside[shown], found[shown]
        low, high = np.zeros(len(outside)), np.ones(len(outside))
        for _ in range(DESATURATION_STEPS):
            middle = (low + high) / 2
            mix = grey[outside] + middle[:, None] * (wanted[outside] - grey[outside])
            trial = inverse(mix, values, found)
            inside = _error(trial, mix, values) <= EXACT
            found = np.where(inside[:, None], trial, found)
            low, high = np.where(inside, middle, low), np.where(inside, high, middle)
        codes[outside] = found
    result: np.ndarray = codes.reshape(shape)
    return result


@dataclass(frozen=True, kw_only=True)
class TableProfile(DeviceProfile):
    """A device described by a 3-D table of the XYZ it shows (white Y = 1)
    at a grid of code values. Its primaries, white, curves and black level
    (see :class:`portray.display.DeviceProfile`) are the shaper-and-matrix
    approximation of the table, whose answer is the first guess of the
    table's inversion.

    Examples
    --------
    A table of sRGB's corners, which the table profile interpolates:

    >>> import numpy as np
    >>> from portray.display import TableProfile, load_profile
    >>> srgb = load_profile("srgb")
    >>> corners = np.stack(np.meshgrid(*[[0.0, 1.0]] * 3, indexing="ij"), -1).reshape(-1, 3)
    >>> table = tuple(srgb.shown_xyz(corners).ravel())
    >>> profile = TableProfile.from_shaper(srgb, table_size=2, table_xyz=table)
    >>> profile.shown_xyz(np.array([0.5, 0.5, 0.5])).round(4).tolist()
    [0.4752, 0.5, 0.5445]
    """

    # The table's side and the XYZ of every grid point, red slowest.
    table_size: int
    table_xyz: tuple[float, ...]

    @classmethod
    def from_shaper(
        cls, shaper: ShaperMatrixProfile, table_size: int, table_xyz: tuple[float, ...]
    ) -> TableProfile:
        """The table beside ``shaper``, its approximation, whose figures
        (name, primaries, curves, ...) the profile takes.

        Examples
        --------
        >>> from portray.display import TableProfile, load_profile
        >>> film = load_profile("film-recorder")
        >>> profile = TableProfile.from_shaper(film, table_size=2, table_xyz=(0.5,) * 24)
        >>> profile.name, profile.transfers == film.transfers
        ('film-recorder', True)
        """
        shared = {each.name: getattr(shaper, each.name) for each in fields(DeviceProfile)}
        return cls(**shared, table_size=table_size, table_xyz=table_xyz)

    def values(self) -> np.ndarray:
        """The table as ``(size, size, size, 3)`` XYZ."""
        return table_values(self.table_size, self.table_xyz)

    def device_codes(
        self, xyz: np.ndarray, scene_white: np.ndarray, options: DisplayOptions, bits: int
    ) -> np.ndarray:
        """The codes whose table XYZ is the colour adapted to the device
        white, with black-point compensation onto the table's own black.
        The table is its own gamut. Colours brighter than white are scaled
        down to white's luminance first (their chromaticity kept); colours
        it cannot show are, with the ``desaturate`` gamut method, moved
        toward the grey of their own luminance just far enough to be shown
        (so their hue stays), and with ``clip`` end on its boundary at the
        nearest colour in cube-root XYZ."""
        from portray.display.colorimetry import bradford_adaptation

        check_methods(options.gamut, options.highlights)

        values = self.values()
        black = values[0, 0, 0]
        adapted = np.asarray(xyz, dtype=float) @ bradford_adaptation(scene_white, self.white_xyz).T
        luminance = adapted[..., 1:2]
        adapted = np.where(luminance > 1.0, adapted / np.maximum(luminance, 1e-12), adapted)
        wanted = black + (1.0 - black[1]) * np.maximum(adapted, 0.0)
        start = encode_channels(
            np.clip(adapted @ np.linalg.inv(self.rgb_to_xyz_matrix()).T, 0.0, 1.0),
            self.transfers,
        )
        codes = inverse(wanted, values, start)
        if options.gamut == "desaturate":
            shown_luminance = np.maximum(adapted[..., 1:2], 0.0)
            grey = black + (1.0 - black[1]) * shown_luminance * self.white_xyz
            codes = _desaturated(wanted, grey, codes, values)
        return quantize(codes, bits)

    def shown_xyz(self, codes: np.ndarray) -> np.ndarray:
        """Trilinear in the table."""
        return forward(codes, self.values())

    def decoded_xyz(self, codes: np.ndarray) -> np.ndarray:
        """The shown XYZ with the table's black taken off and its white
        scaled back to Y = 1."""
        xyz = self.shown_xyz(codes)
        black = self.shown_xyz(np.zeros((1, 3)))[0]
        result: np.ndarray = (xyz - black) / (1.0 - black[1])
        return result

    def model_fields(self) -> dict[str, Any]:
        """The table."""
        return {"table": {"size": self.table_size, "xyz": list(self.table_xyz)}}
