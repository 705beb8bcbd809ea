"""The transport interface: moving bytes to and from a device, nothing
else. Devices' command logic is written against this and never touches
pyserial or pyusb, so that it can be tested against scripted transports
and simulators.

Every transport logs its traffic at debug level on the ``devices.traffic``
logger as hex dumps.
"""

from __future__ import annotations

import logging
import time
from abc import ABC, abstractmethod
from types import TracebackType
from typing import TypeVar

from devices.errors import TransportTimeout

traffic = logging.getLogger("devices.traffic")


def hex_dump(data: bytes, limit: int = 64) -> str:
    """``01 10 00 00 |....|``, cut after ``limit`` bytes."""
    shown = data[:limit]
    text = "".join(chr(b) if 32 <= b < 127 else "." for b in shown)
    more = f" ... ({len(data)} bytes)" if len(data) > limit else ""
    return f"{shown.hex(' ')} |{text}|{more}"


_Transport = TypeVar("_Transport", bound="Transport")


class Transport(ABC):
    """A byte pipe to one device. ``timeout`` (seconds) bounds each read."""

    name = "transport"

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout

    @abstractmethod
    def _write(self, data: bytes) -> None: ...

    @abstractmethod
    def _read_some(self, limit: int, deadline: float) -> bytes:
        """Up to ``limit`` bytes, at least one unless ``deadline`` passes
        (then possibly none)."""

    @abstractmethod
    def close(self) -> None: ...

    def discard_input(self) -> None:  # noqa: B027 - a no-op is right for unbuffered transports
        """Drops whatever has arrived and not been read."""

    def reopen(self) -> None:  # noqa: B027 - nothing to do for transports that cannot vanish
        """Connects again after the device went away (a USB device that was
        unplugged or power-cycled comes back as a new device)."""

    def write(self, data: bytes) -> None:
        """Sends ``data``."""
        if traffic.isEnabledFor(logging.DEBUG):
            traffic.debug("%s > %s", self.name, hex_dump(data))
        self._write(data)

    def read_exact(self, count: int, timeout: float | None = None) -> bytes:
        """Exactly ``count`` bytes, or :class:`TransportTimeout` holding what came."""
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        received = bytearray()
        while len(received) < count:
            chunk = self._read_some(count - len(received), deadline)
            if not chunk:
                if time.monotonic() >= deadline:
                    self._log_received(bytes(received))
                    raise TransportTimeout(
                        f"{self.name}: {len(received)} of {count} bytes arrived in time",
                        bytes(received),
                    )
                continue
            received += chunk
        self._log_received(bytes(received))
        return bytes(received)

    def read_until(
        self, terminator: bytes, limit: int = 4096, timeout: float | None = None
    ) -> bytes:
        """Bytes up to and including ``terminator`` (at most ``limit``)."""
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        received = bytearray()
        while not received.endswith(terminator):
            if len(received) >= limit:
                raise TransportTimeout(
                    f"{self.name}: no {terminator!r} within {limit} bytes", bytes(received)
                )
            chunk = self._read_some(1, deadline)
            if not chunk and time.monotonic() >= deadline:
                self._log_received(bytes(received))
                raise TransportTimeout(
                    f"{self.name}: no {terminator!r} arrived in time", bytes(received)
                )
            received += chunk
        self._log_received(bytes(received))
        return bytes(received)

    def _log_received(self, data: bytes) -> None:
        if data and traffic.isEnabledFor(logging.DEBUG):
            traffic.debug("%s < %s", self.name, hex_dump(data))

    def __enter__(self: _Transport) -> _Transport:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()
