"""Device profiles: what an output device does with RGB values.

Every profile is a :class:`DeviceProfile`, which holds what all devices
share (name, primaries, white, transfer curves, black level, bits and
where the figures come from), and is one of two kinds:

* a :class:`portray.display.shaper_matrix.ShaperMatrixProfile` (displays):
  the light is those primaries, white, black level and curves, nothing
  more;
* a :class:`portray.display.table.TableProfile` (film): a 3-D table of the
  XYZ the device shows, the shared figures its shaper-and-matrix
  approximation.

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

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from devices.framebuffer import CHANNELS
from portray.display.gamut import DisplayOptions
from portray.display.transfer import Transfer
from portray.errors import PortrayError

FORMAT = "portray-display-profile"
FORMAT_VERSION = 1

Primaries = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]


class ProfileError(PortrayError, ValueError):
    """A profile that does not exist or cannot be read."""


@dataclass(frozen=True)
class DeviceProfile(ABC):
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
    transfers
        One :class:`Transfer` per channel, red, green, blue.
    black_level
        Luminance at code 0 relative to the white's (0 for an ideal device).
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

    @abstractmethod
    def device_codes(
        self, xyz: np.ndarray, scene_white: np.ndarray, options: DisplayOptions, bits: int
    ) -> np.ndarray:
        """The ``bits``-bit integer code values that show scene XYZ
        (``(..., 3)``, of white ``scene_white``) on the device."""

    @abstractmethod
    def shown_xyz(self, codes: np.ndarray) -> np.ndarray:
        """The XYZ the device shows for code values in [0, 1]
        (``(..., 3)``), black level included, relative to the device white
        (Y = 1)."""

    @abstractmethod
    def decoded_xyz(self, codes: np.ndarray) -> np.ndarray:
        """The colour, relative to the device white, that encoding turns
        into these code values in [0, 1]: :meth:`shown_xyz` with the
        black-point compensation of encoding taken off (black 0)."""

    def describe(self) -> str:
        """A one-line identification for image metadata."""
        return f"{self.name} ({FORMAT} v{FORMAT_VERSION})"

    @abstractmethod
    def model_fields(self) -> dict[str, Any]:
        """The fields of the profile's document that only its kind has,
        which :meth:`to_json` places after ``bits``.

        Examples
        --------
        >>> from portray.display import load_profile
        >>> load_profile("srgb").model_fields()
        {}
        """

    def to_json(self) -> dict[str, Any]:
        """The profile as the JSON object :func:`portray.display.parse_profile`
        reads."""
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
            **self.model_fields(),
        }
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
