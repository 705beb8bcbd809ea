"""USB bulk devices through pyusb: found by vendor and product id (and
serial number), one interface claimed, bulk OUT and IN endpoints, control
transfers and clearing a halted endpoint.

The backend is libusb unless one is given (the simulated Comtal passes its
own pyusb backend): the copy that the ``libusb-package`` wheel ships, so that
a fresh machine needs no system libusb, else the system's. A machine where
neither loads gets an actionable error when the device is opened, never at
import.
"""

from __future__ import annotations

import contextlib
import time
from typing import Any

from devices.errors import BackendMissing, DeviceError, Disconnected
from devices.transport import Transport, hex_dump, traffic

# errno values pyusb reports for a device that has gone away.
GONE = {19, 5}  # ENODEV, EIO
TIMED_OUT = {110, 60}  # ETIMEDOUT (Linux, BSD)
TIMEOUT = 2.0  # seconds a read waits, unless told otherwise


def parse_usb_id(text: str) -> tuple[int, int]:
    """``"0x1234:5678"`` or ``"1234:5678"`` (hex) as vendor and product ids."""
    parts = text.split(":")
    try:
        vendor, product = (int(part, 16) for part in parts)
        if len(parts) != 2 or not (0 <= vendor <= 0xFFFF and 0 <= product <= 0xFFFF):
            raise ValueError
    except ValueError:
        raise DeviceError(
            f"{text!r}: expected VENDOR:PRODUCT in hexadecimal, such as 1f1e:0120"
        ) from None
    return vendor, product


def libusb_backend() -> Any:
    """pyusb's libusb 1.0 backend on the library the ``libusb-package`` wheel
    ships; ``None`` (pyusb then searches the system) where that package is
    missing or its library does not load."""
    try:
        import libusb_package
    except ImportError:
        return None
    try:
        return libusb_package.get_libusb1_backend()
    except (OSError, ValueError):
        return None


class UsbTransport(Transport):
    """A USB device with one bulk OUT and one bulk IN endpoint.

    Parameters
    ----------
    vendor, product
        The device's ids; ``serial_number`` picks one of several.
    interface
        The interface to claim; the first OUT and IN bulk endpoints on it
        are used.
    backend
        A pyusb backend; ``None`` uses libusb.
    """

    def __init__(
        self,
        vendor: int,
        product: int,
        serial_number: str | None = None,
        interface: int = 0,
        timeout: float = TIMEOUT,
        backend: Any = None,
    ) -> None:
        super().__init__(timeout)
        self.name = f"usb {vendor:04x}:{product:04x}" + (
            f" {serial_number}" if serial_number else ""
        )
        try:
            import usb.core
            import usb.util
        except ImportError:
            raise BackendMissing(
                f"{self.name}: USB devices need pyusb: pip install pyusb"
            ) from None
        self._usb: Any = usb
        self._vendor, self._product, self._serial = vendor, product, serial_number
        self._interface_number, self._backend = interface, backend
        self._pending = bytearray()
        self._open()

    def _open(self) -> None:
        usb = self._usb

        def wanted(device: Any) -> bool:
            if self._serial is None:
                return True
            try:
                return bool(usb.util.get_string(device, device.iSerialNumber) == self._serial)
            except (usb.core.USBError, ValueError):
                return False

        try:
            device = usb.core.find(
                idVendor=self._vendor,
                idProduct=self._product,
                custom_match=wanted,
                backend=self._backend if self._backend is not None else libusb_backend(),
            )
        except usb.core.NoBackendError:
            raise BackendMissing(
                f"{self.name}: no USB backend: pip install libusb-package (portray's own "
                "dependency: reinstall portray), or install libusb (Debian/Ubuntu: apt install "
                "libusb-1.0-0; macOS: brew install libusb), or use the simulated device"
            ) from None
        if device is None:
            raise Disconnected(f"{self.name}: no such device is connected")
        try:
            device.set_configuration()
            configuration = device.get_active_configuration()
            interface = configuration[(self._interface_number, 0)]
            usb.util.claim_interface(device, self._interface_number)

            def endpoint(direction: int) -> Any:
                return usb.util.find_descriptor(
                    interface,
                    custom_match=lambda e: (
                        usb.util.endpoint_direction(e.bEndpointAddress) == direction
                        and usb.util.endpoint_type(e.bmAttributes) == usb.util.ENDPOINT_TYPE_BULK
                    ),
                )

            self._out = endpoint(usb.util.ENDPOINT_OUT)
            self._in = endpoint(usb.util.ENDPOINT_IN)
        except usb.core.USBError as error:
            raise DeviceError(
                f"{self.name}: cannot claim interface {self._interface_number}: {error}"
            ) from None
        if self._out is None or self._in is None:
            raise DeviceError(
                f"{self.name}: interface {self._interface_number} has no bulk OUT and IN endpoints"
            )
        self._device = device
        self._pending.clear()

    def reopen(self) -> None:
        """Finds and claims the device again (after a disconnect)."""
        self.close()
        self._open()

    def _failure(self, error: Any, doing: str) -> DeviceError:
        if (
            getattr(error, "errno", None) in GONE
            or getattr(error, "backend_error_code", None) == -4
        ):
            return Disconnected(f"{self.name}: the device went away while {doing}")
        return DeviceError(f"{self.name}: {doing} failed: {error}")

    def _connected(self) -> None:
        if getattr(self, "_device", None) is None:
            raise Disconnected(f"{self.name}: not connected (the device went away)")

    def _write(self, data: bytes) -> None:
        self._connected()
        try:
            written = self._out.write(data, timeout=int(self.timeout * 1000))
        except self._usb.core.USBError as error:
            raise self._failure(error, "writing") from None
        if written != len(data):
            raise DeviceError(f"{self.name}: wrote {written} of {len(data)} bytes")

    def _read_some(self, limit: int, deadline: float) -> bytes:
        if not self._pending:
            self._connected()
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return b""
            try:
                packet = self._in.read(65536, timeout=max(1, int(remaining * 1000)))
            except self._usb.core.USBTimeoutError:
                return b""
            except self._usb.core.USBError as error:
                if getattr(error, "errno", None) in TIMED_OUT:
                    return b""
                raise self._failure(error, "reading") from None
            self._pending += bytes(packet)
        chunk = bytes(self._pending[:limit])
        del self._pending[:limit]
        return chunk

    def discard_input(self) -> None:
        self._pending.clear()
        self._connected()
        while True:
            try:
                packet = self._in.read(65536, timeout=1)
            except self._usb.core.USBTimeoutError:
                return
            except self._usb.core.USBError as error:
                failure = self._failure(error, "discarding input")
                if isinstance(failure, Disconnected):
                    raise failure from None
                return
            if not packet:
                return

    def control(
        self, request_type: int, request: int, value: int, index: int, data: bytes | int
    ) -> bytes:
        """A control transfer: ``data`` is the payload (OUT) or the length
        to read (IN); returns what was read."""
        try:
            result = self._device.ctrl_transfer(
                request_type, request, value, index, data, timeout=int(self.timeout * 1000)
            )
        except self._usb.core.USBError as error:
            raise self._failure(error, "a control transfer") from None
        if isinstance(result, int):
            return b""
        received = bytes(result)
        if traffic.isEnabledFor(10):
            traffic.debug("%s control < %s", self.name, hex_dump(received))
        return received

    def clear_halt(self) -> None:
        """Clears a stall on both bulk endpoints."""
        try:
            self._out.clear_halt()
            self._in.clear_halt()
        except self._usb.core.USBError as error:
            raise self._failure(error, "clearing a halt") from None

    def close(self) -> None:
        device = getattr(self, "_device", None)
        if device is not None:
            with contextlib.suppress(self._usb.core.USBError):
                self._usb.util.dispose_resources(device)
            self._device = None
