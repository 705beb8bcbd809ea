"""Device profiles: what an output device does with RGB values.

Every profile answers to one interface, :class:`DeviceProfile`, and is
one of two kinds:

* a :class:`ShaperMatrixProfile` (displays): the chromaticities of the
  device's primaries and white, its black level, and a transfer curve per
  channel (a gamma, the sRGB curve, or a 1-D table measured by
  calibration);
* a :class:`portray.display.table.TableProfile` (film): a 3-D table of the
  XYZ the device shows, beside a shaper-and-matrix approximation of it.

Profiles are versioned JSON files (``docs/display.md`` describes every
field), read and written by :mod:`portray.display.profile_file`.

Examples
--------
>>> from portray.display import load_profile
>>> profile = load_profile("srgb")
>>> profile.name, profile.white
('srgb', (0.3127, 0.329))
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from devices.framebuffer import CHANNELS
from portray.display.gamut import DisplayOptions, check_methods
from portray.display.transfer import Transfer, code_thresholds, decode_channels
from portray.errors import PortrayError

FORMAT = "portray-display-profile"
FORMAT_VERSION = 1

Primaries = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]


class ProfileError(PortrayError, ValueError):
    """A profile that does not exist or cannot be read."""


class DeviceProfile(Protocol):
    """An output device: what the display pipeline and the picture readers
    ask of a profile, whichever kind it is.

    Attributes
    ----------
    name
        The profile's name (what ``--display`` takes for shipped ones).
    primaries
        CIE 1931 xy of the red, green and blue primaries.
    white
        CIE 1931 xy of the device white (all channels at full code).
    black_level
        Luminance at code 0 relative to the white's (0 for an ideal device).
    transfers
        One :class:`Transfer` per channel, red, green, blue.
    bits
        Bits per channel of the device's code values.
    description, source
        What the device is, and where its figures come from.
    placeholder
        Whether the figures are a stand-in until the device is measured.
    extra
        What made the profile (``{"calibration": {...}}``: a calibration
        session's statistics and provenance), carried through unchanged.
    """

    @property
    def name(self) -> str: ...
    @property
    def primaries(self) -> Primaries: ...
    @property
    def white(self) -> tuple[float, float]: ...
    @property
    def transfers(self) -> tuple[Transfer, Transfer, Transfer]: ...
    @property
    def black_level(self) -> float: ...
    @property
    def bits(self) -> int: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def placeholder(self) -> bool: ...
    @property
    def extra(self) -> dict[str, Any]: ...
    @property
    def white_xyz(self) -> np.ndarray:
        """The device white as XYZ with Y = 1."""

    def rgb_to_xyz_matrix(self) -> np.ndarray:
        """The matrix from the device's linear RGB to XYZ."""

    def xyz_to_device_matrix(self, scene_white: np.ndarray) -> np.ndarray:
        """From scene XYZ of white ``scene_white`` to the device's linear RGB."""

    def device_codes(
        self, xyz: np.ndarray, scene_white: np.ndarray, options: DisplayOptions, bits: int
    ) -> np.ndarray:
        """The ``bits``-bit integer code values that show scene XYZ
        (``(..., 3)``, of white ``scene_white``) on the device."""

    def shown_xyz(self, codes: np.ndarray) -> np.ndarray:
        """The XYZ the device shows for code values in [0, 1]
        (``(..., 3)``), black level included, relative to the device white
        (Y = 1)."""

    def decoded_xyz(self, codes: np.ndarray) -> np.ndarray:
        """The colour, relative to the device white, that encoding turns
        into these code values in [0, 1]: :meth:`shown_xyz` with the
        black-point compensation of encoding taken off (black 0)."""

    def describe(self) -> str:
        """A one-line identification for image metadata."""

    def to_json(self) -> dict[str, Any]:
        """The profile as the JSON object :func:`portray.display.parse_profile`
        reads."""


@dataclass(frozen=True)
class ShaperMatrixProfile:
    """A device whose light is a 3 x 3 matrix of per-channel curves:
    primaries, white, black level, transfer curves (see
    :class:`DeviceProfile` for the attributes).

    Examples
    --------
    >>> import numpy as np
    >>> from portray.display import ShaperMatrixProfile, Transfer
    >>> linear = Transfer("gamma", gamma=1.0)
    >>> profile = ShaperMatrixProfile(
    ...     "rec709-linear",
    ...     ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06)),
    ...     (0.3127, 0.3290),
    ...     (linear, linear, linear),
    ... )
    >>> profile.shown_xyz(np.array([1.0, 1.0, 1.0])).round(4).tolist()
    [0.9505, 1.0, 1.0891]
    """

    name: str
    primaries: Primaries
    white: tuple[float, float]
    transfers: tuple[Transfer, Transfer, Transfer]
    black_level: float = 0.0
    bits: int = 8
    description: str = ""
    source: str = ""
    placeholder: bool = False
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def white_xyz(self) -> np.ndarray:
        """The device white as XYZ with Y = 1."""
        from portray.display.colorimetry import xy_to_xyz

        return xy_to_xyz(self.white)

    def rgb_to_xyz_matrix(self) -> np.ndarray:
        """The matrix from the device's linear RGB to XYZ
        (:func:`portray.display.colorimetry.rgb_to_xyz_matrix`)."""
        from portray.display.colorimetry import rgb_to_xyz_matrix

        return rgb_to_xyz_matrix(self.primaries, self.white)

    def xyz_to_device_matrix(self, scene_white: np.ndarray) -> np.ndarray:
        """From scene XYZ of white ``scene_white`` to the device's linear RGB
        (:func:`portray.display.colorimetry.xyz_to_device_matrix`)."""
        from portray.display.colorimetry import xyz_to_device_matrix

        return xyz_to_device_matrix(self.primaries, self.white, scene_white)

    def device_codes(
        self, xyz: np.ndarray, scene_white: np.ndarray, options: DisplayOptions, bits: int
    ) -> np.ndarray:
        """What ``quantize(encode_channels(xyz_to_device_linear(...)), bits)``
        gives, bit for bit, from ``portray._core.device_codes``: the same
        arithmetic in one pass, and each curve's inverse as a search among
        the linear values where its codes begin. spotlit's 512 x 512 render
        takes 7 ms against 44 ms in 8 bits (most of them the power function)
        and 12 ms against 52 ms in 16; the same picture tiled to
        4096 x 4096, 0.46 s and 0.66 s against 3.2 s and 3.1 s."""
        from portray import _core

        check_methods(options.gamut, options.highlights)
        values = np.ascontiguousarray(xyz, dtype=np.float32 if xyz.dtype == np.float32 else float)
        matrix = self.xyz_to_device_matrix(scene_white)
        codes = _core.device_codes(
            values.tobytes(),
            values.itemsize,
            [float(value) for value in matrix.ravel()],
            [float(value) for value in self.rgb_to_xyz_matrix()[1]],
            options.gamut,
            options.highlights,
            [code_thresholds(transfer, bits).tobytes() for transfer in self.transfers],
            bits,
        )
        dtype = np.uint8 if bits <= 8 else np.uint16
        return np.frombuffer(codes, dtype=dtype).reshape(values.shape)

    def shown_xyz(self, codes: np.ndarray) -> np.ndarray:
        """Each channel's light through its curve, lifted onto the black
        level, through the matrix."""
        light = decode_channels(codes, self.transfers)
        emitted = self.black_level + (1.0 - self.black_level) * light
        result: np.ndarray = emitted @ self.rgb_to_xyz_matrix().T
        return result

    def decoded_xyz(self, codes: np.ndarray) -> np.ndarray:
        """Each channel's light through its curve, through the matrix (the
        black level left out, as encoding leaves it out)."""
        result: np.ndarray = decode_channels(codes, self.transfers) @ self.rgb_to_xyz_matrix().T
        return result

    def describe(self) -> str:
        """A one-line identification for image metadata."""
        return f"{self.name} ({FORMAT} v{FORMAT_VERSION})"

    def to_json(self, table: dict[str, Any] | None = None) -> dict[str, Any]:
        """The profile as the JSON object :func:`portray.display.parse_profile`
        reads; a table profile's ``table`` field, when given, goes where the
        format has it, after the bits."""
        document: dict[str, Any] = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "placeholder": self.placeholder,
            "primaries": {
                channel: list(xy) for channel, xy in zip(CHANNELS, self.primaries, strict=True)
            },
            "white": list(self.white),
            "black_level": self.black_level,
            "bits": self.bits,
        }
        if table is not None:
            document["table"] = table
        if "calibration" in self.extra:
            document["calibration"] = self.extra["calibration"]
        if len(set(self.transfers)) == 1:
            document["transfer"] = self.transfers[0].to_json()
        else:
            document["transfer"] = {
                channel: transfer.to_json()
                for channel, transfer in zip(CHANNELS, self.transfers, strict=True)
            }
        return document
