"""Serial lines through pyserial: device paths (``/dev/ttyUSB0``, a USB
serial adapter, a pseudo-terminal) and pyserial URLs (``socket://host:port``,
``rfc2217://``, ``loop://``)."""

from __future__ import annotations

import errno
import time
from typing import Any

from devices.errors import BackendMissing, DeviceError, Disconnected
from devices.transport import Transport

try:
    from termios import error as TermiosError
except ImportError:  # not POSIX: pyserial raises only its own errors there
    TermiosError = OSError  # type: ignore[misc,assignment]

PARITIES = {"none": "N", "even": "E", "odd": "O", "mark": "M", "space": "S"}
TIMEOUT = 1.0  # seconds a read waits, unless told otherwise


class SerialTransport(Transport):
    """A serial port: ``SerialTransport("/dev/ttyUSB0", baudrate=9600)``.

    Parameters
    ----------
    port
        A device path or a pyserial URL.
    baudrate, parity, stopbits
        Line settings (``parity`` none, even, odd, mark or space).
    rtscts, xonxoff
        Hardware (RTS/CTS) or software (XON/XOFF) flow control.
    timeout
        Seconds each read may wait.
    """

    def __init__(
        self,
        port: str,
        baudrate: int = 9600,
        parity: str = "none",
        stopbits: float = 1,
        rtscts: bool = False,
        xonxoff: bool = False,
        timeout: float = TIMEOUT,
    ) -> None:
        super().__init__(timeout)
        self.name = port
        if parity not in PARITIES:
            raise DeviceError(f"{port}: parity {parity!r}: expected one of {', '.join(PARITIES)}")
        try:
            import serial
        except ImportError:
            raise BackendMissing(
                f"{port}: serial ports need pyserial: pip install pyserial"
            ) from None
        self._serial_module: Any = serial
        try:
            self._port: Any = serial.serial_for_url(
                port,
                baudrate=baudrate,
                parity=PARITIES[parity],
                stopbits=stopbits,
                rtscts=rtscts,
                xonxoff=xonxoff,
                timeout=0.05,
                write_timeout=max(timeout, 1.0),
                exclusive=True if port.startswith("/") else None,
            )
        except (serial.SerialException, ValueError, OSError) as error:
            raise DeviceError(f"{port}: cannot open the serial port: {error}") from None

    def _write(self, data: bytes) -> None:
        try:
            self._port.write(data)
            self._port.flush()
        # A line that hung up fails in termios calls too (tcdrain, tcflush),
        # whose error is not an OSError.
        except (self._serial_module.SerialException, OSError, TermiosError) as error:
            raise Disconnected(f"{self.name}: writing failed: {_cause(error)}") from None

    def _read_some(self, limit: int, deadline: float) -> bytes:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return b""
        try:
            self._port.timeout = min(remaining, 0.05)
            waiting = self._port.in_waiting
            data: bytes = self._port.read(min(limit, max(waiting, 1)))
        except (self._serial_module.SerialException, OSError, TermiosError) as error:
            raise Disconnected(f"{self.name}: reading failed: {_cause(error)}") from None
        return data

    def discard_input(self) -> None:
        try:
            self._port.reset_input_buffer()
        except (self._serial_module.SerialException, OSError, TermiosError) as error:
            raise Disconnected(f"{self.name}: {_cause(error)}") from None

    def close(self) -> None:
        port = getattr(self, "_port", None)
        if port is not None:
            port.close()


def _cause(error: Exception) -> str:
    """The system's words for a failed port call: termios reports
    ``(errno, text)`` and OSError its ``strerror``; an input/output error
    on a serial line means it hung up (the device was switched off or
    unplugged)."""
    arguments = error.args
    if isinstance(error, OSError) and error.strerror:
        text, number = error.strerror, error.errno
    elif len(arguments) == 2 and isinstance(arguments[0], int) and isinstance(arguments[1], str):
        number, text = arguments
    else:
        return str(error)
    if number == errno.EIO:
        return f"{text}: the line hung up (is the device switched on and plugged in?)"
    return text
