# Temporary re-export (issue 19): removed when the importers are updated.
"""The Matrix 3000 driver moved to ``devices.matrix3000``; its errors are
the film recorder interface's (``devices.film_recorder``)."""

from devices.film_recorder import ExposureInterrupted, RecorderError, UnexpectedExposure
from devices.matrix3000 import Matrix3000

__all__ = ["ExposureInterrupted", "Matrix3000", "RecorderError", "UnexpectedExposure"]
