"""The errors devices report, and the root of every error portray reports.

Messages say what failed and what state the device is left in, so that
nobody mistakes a partial load for a picture. :class:`PortrayError` is
defined here, in the lowest package, so that every package's errors share
one root without any package importing one above it; the command line turns
it into one ``portray: error:`` line, in one place.
"""

from __future__ import annotations


class PortrayError(Exception):
    """A failure caused by input or by a device, reported by message rather
    than traceback. Every package's errors derive from it."""


class DeviceError(PortrayError):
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


class NoValidReply(DeviceError):
    """A command was sent as many times as the driver tries and never drew
    a valid reply: the line or the device is failing."""


class LoadFailed(DeviceError):
    """A picture could not be loaded into a frame buffer and verified; the
    message says what the frame buffer now shows."""
