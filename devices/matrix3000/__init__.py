"""The Matrix Model 3000 film recorder on a serial line
(docs/protocols/matrix3000.md)."""

from devices.matrix3000.driver import Matrix3000
from devices.matrix3000.protocol import IDENTITY

__all__ = ["IDENTITY", "Matrix3000"]
