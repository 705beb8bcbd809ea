"""Opening a frame buffer, real or simulated: the one place that knows how
each is reached (the 8-bit frame buffer on a serial line, the Comtal on
USB; their simulations behind a pseudo-terminal and a pyusb backend)."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any

from devices import serial_transport, usb_transport
from devices.comtal import driver as comtal_driver
from devices.errors import DeviceError
from devices.fb8 import driver as fb8_driver
from devices.framebuffer import FRAMEBUFFERS, FrameBuffer, VideoSource
from devices.sim.faults import Faults


@dataclass(frozen=True)
class Timing:
    """How long to wait for a frame buffer: the read timeouts of its line,
    whether the 8-bit frame buffer's reply timeouts allow each byte's time
    on the line at the baud rate (10 / baud seconds), and the drivers'
    pauses before sending again and wait for a Comtal that went away. The
    defaults are the transports' and drivers' own."""

    serial_timeout: float = serial_transport.TIMEOUT
    usb_timeout: float = usb_transport.TIMEOUT
    paced: bool = True
    fb8_resync_delay: float = fb8_driver.RESYNC_DELAY
    comtal_resync_delay: float = comtal_driver.RESYNC_DELAY
    reconnect_timeout: float = comtal_driver.RECONNECT_TIMEOUT


@dataclass
class FrameBufferConnection:
    """An open frame buffer: its ``driver``, the simulated ``device`` (whose
    video a monitor or film recorder sees; ``None`` for real hardware), and
    everything opened for them, closed by :meth:`close` or on leaving a
    ``with`` block."""

    driver: FrameBuffer
    device: VideoSource | None
    closers: list[Any] = field(default_factory=list)

    def close(self) -> None:
        """Closes every part, even when one fails to close; then raises the
        first failure."""
        closers, self.closers = self.closers, []
        _close(closers)

    def __enter__(self) -> FrameBufferConnection:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def open_framebuffer(
    kind: str,
    *,
    simulated: bool = False,
    port: str | None = None,
    usb: str | None = None,
    baud: int = 38400,
    timing: Timing | None = None,
    faults: Faults | None = None,
) -> FrameBufferConnection:
    """Opens a frame buffer of ``kind`` (one of
    :data:`~devices.framebuffer.FRAMEBUFFERS`).

    Parameters
    ----------
    simulated
        The simulated device (with ``faults`` injected), not hardware.
    port
        The 8-bit frame buffer's serial port or pyserial URL (hardware).
    usb
        The Comtal's ``VID:PID`` in hexadecimal (hardware; default the
        Comtal's own ids).
    baud
        The 8-bit frame buffer's line rate.
    timing
        The timeouts and pauses (default :class:`Timing`'s, the drivers' own).
    faults
        Fault injection for the simulated device.

    Returns
    -------
    FrameBufferConnection
        The driver and, when simulated, the device; close it when done.

    Raises
    ------
    DeviceError
        The hardware could not be opened (nothing is left open).

    Examples
    --------
    >>> with open_framebuffer("comtal", simulated=True) as comtal:
    ...     comtal.driver.identify()
    'COMTAL VISION ONE/20 512x512x24 OVERLAY V1'
    """
    if kind not in FRAMEBUFFERS:
        raise ValueError(f"frame buffer {kind!r}: expected one of {', '.join(FRAMEBUFFERS)}")
    timing = timing or Timing()
    closers: list[Any] = []
    try:
        if kind == "fb8":
            driver, device = _fb8(closers, simulated, port, baud, timing, faults)
        else:
            driver, device = _comtal(closers, simulated, usb, timing, faults)
    except BaseException:
        # What was opened before the failure is closed; the failure is what is reported.
        with contextlib.suppress(DeviceError, OSError):
            _close(closers)
        raise
    return FrameBufferConnection(driver, device, closers)


def _close(closers: list[Any]) -> None:
    failure: DeviceError | OSError | None = None
    for closer in closers:
        try:
            closer.close()
        except (DeviceError, OSError) as error:
            failure = failure or error
    if failure is not None:
        raise failure


def _fb8(
    closers: list[Any],
    simulated: bool,
    port: str | None,
    baud: int,
    timing: Timing,
    faults: Faults | None,
) -> tuple[FrameBuffer, VideoSource | None]:
    from devices.fb8 import Fb8Driver
    from devices.serial_transport import SerialTransport

    device = None
    if simulated:
        from devices.sim.fb8 import PtyServer

        server = PtyServer(faults=faults)
        closers.append(server)
        port, device = server.port, server.device
    if port is None:
        raise ValueError("a real 8-bit frame buffer needs its serial port")
    line = SerialTransport(port, baudrate=baud, timeout=timing.serial_timeout)
    closers.insert(0, line)
    seconds_per_byte = 10 / baud if timing.paced else 0.0
    driver = Fb8Driver(
        line, seconds_per_byte=seconds_per_byte, resync_delay=timing.fb8_resync_delay
    )
    return driver, device


def _comtal(
    closers: list[Any],
    simulated: bool,
    usb: str | None,
    timing: Timing,
    faults: Faults | None,
) -> tuple[FrameBuffer, VideoSource | None]:
    from devices.comtal import PRODUCT_ID, VENDOR_ID, ComtalDriver
    from devices.usb_transport import UsbTransport, parse_usb_id

    device = None
    backend = None
    vendor, product = parse_usb_id(usb) if usb else (VENDOR_ID, PRODUCT_ID)
    if simulated:
        from devices.sim.comtal import ComtalSimulator
        from devices.sim.usb_backend import SimulatedUsbBackend

        device = ComtalSimulator(faults=faults)
        backend = SimulatedUsbBackend(device)
    transport = UsbTransport(vendor, product, timeout=timing.usb_timeout, backend=backend)
    closers.append(transport)
    driver = ComtalDriver(
        transport,
        resync_delay=timing.comtal_resync_delay,
        reconnect_timeout=timing.reconnect_timeout,
    )
    return driver, device
