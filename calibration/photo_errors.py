"""The error for a photograph file that is damaged or cut short, in the
words every reader (OpenImageIO's, LibRaw's, the JPEG coefficients')
uses."""

from __future__ import annotations

from pathlib import Path

from calibration.geometry import MeasurementError


class DamagedPhotoError(MeasurementError):
    """A photograph file that is cut short or corrupt."""


def damaged_photo(path: Path, why: str) -> DamagedPhotoError:
    """The error for ``path``, damaged or cut short as ``why`` says."""
    return DamagedPhotoError(
        f"{path.name}: the file is damaged or cut short ({why}); copy it from the camera again"
    )
