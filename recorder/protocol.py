# Temporary re-export (issue 19): removed when the importers are updated.
"""The Matrix 3000 protocol moved to ``devices.matrix3000.protocol``."""

from devices.matrix3000.protocol import CHANNEL_LETTERS, Flags, Status

__all__ = ["CHANNEL_LETTERS", "Flags", "Status"]
