"""The errors devices report. Messages say what failed and what state the
device is left in, so that nobody mistakes a partial load for a picture."""

from __future__ import annotations


class DeviceError(Exception):
    """A device operation failed; the message says what and where."""


class BackendMissing(DeviceError):
    """An optional transport backend (libusb, pyserial) is not available."""


class TransportTimeout(DeviceError):
    """Fewer bytes arrived than were asked for within the timeout."""

    def __init__(self, message: str, received: bytes = b"") -> None:
        super().__init__(message)
        self.received = received


class Disconnected(DeviceError):
    """The device went away (unplugged, powered off, port closed)."""


class ProtocolError(DeviceError):
    """A reply that breaks the device's documented protocol."""
