"""Transports: reading exactly and up to a terminator, timeouts, traffic
logging, and actionable errors for missing backends."""

from __future__ import annotations

import logging

import pytest

from devices.errors import BackendMissing, DeviceError, Disconnected, TransportTimeout
from devices.serial_transport import SerialTransport
from devices.transport import hex_dump
from devices.usb_transport import UsbTransport, parse_usb_id


def test_loopback_reads_exactly_and_until() -> None:
    with SerialTransport("loop://", baudrate=9600, timeout=0.2) as line:
        line.write(b"hello\r\nworld")
        assert line.read_until(b"\r\n") == b"hello\r\n"
        assert line.read_exact(3) == b"wor"
        with pytest.raises(TransportTimeout) as caught:
            line.read_exact(5)
        assert caught.value.received == b"ld"
        assert "2 of 5 bytes" in str(caught.value)
        line.write(b"no end")
        with pytest.raises(TransportTimeout, match="no b'\\\\n' arrived"):
            line.read_until(b"\n")


def test_line_settings_are_checked() -> None:
    with pytest.raises(DeviceError, match="parity 'bad'"):
        SerialTransport("loop://", parity="bad")
    with pytest.raises(DeviceError, match="cannot open the serial port"):
        SerialTransport("/dev/no-such-port")
    line = SerialTransport("loop://", baudrate=19200, parity="even", rtscts=True)
    line.close()


def test_traffic_is_logged_as_hex(caplog: pytest.LogCaptureFixture) -> None:
    with (
        caplog.at_level(logging.DEBUG, logger="devices.traffic"),
        SerialTransport("loop://") as line,
    ):
        line.write(b"\x01AB")
        line.read_exact(3)
    messages = [record.getMessage() for record in caplog.records]
    assert "loop:// > 01 41 42 |.AB|" in messages
    assert "loop:// < 01 41 42 |.AB|" in messages
    assert hex_dump(bytes(100), limit=4) == "00 00 00 00 |....| ... (100 bytes)"


def test_missing_libusb_is_an_actionable_error_at_open(monkeypatch: pytest.MonkeyPatch) -> None:
    import usb.core

    def no_backend(**_: object) -> None:
        raise usb.core.NoBackendError("No backend available")

    monkeypatch.setattr(usb.core, "find", no_backend)
    with pytest.raises(BackendMissing, match="install libusb"):
        UsbTransport(0x1F1E, 0x0120)


def test_libusb_comes_with_portray() -> None:
    """The libusb-package wheel's library loads, so pyusb searches the bus
    on a machine without a system libusb: an absent device is 'not
    connected', not a missing backend."""
    import usb.core

    from devices.usb_transport import libusb_backend

    backend = libusb_backend()
    assert backend is not None
    assert usb.core.find(idVendor=0xFFFF, idProduct=0xFFFE, backend=backend) is None
    with pytest.raises(Disconnected, match="no such device is connected"):
        UsbTransport(0xFFFF, 0xFFFE)


def test_usb_ids_and_absent_devices() -> None:
    assert parse_usb_id("1f1e:0120") == (0x1F1E, 0x0120)
    assert parse_usb_id("0x1F1E:0x0120") == (0x1F1E, 0x0120)
    for text in ("1f1e", "1f1e:zz", "1:2:3", "10000:1"):
        with pytest.raises(DeviceError, match="expected VENDOR:PRODUCT"):
            parse_usb_id(text)
    from devices.sim.usb_backend import SimulatedUsbBackend

    backend = SimulatedUsbBackend()
    with pytest.raises(Disconnected, match="no such device"):
        UsbTransport(0x1F1E, 0x0121, backend=backend)
    with pytest.raises(Disconnected, match="no such device"):
        UsbTransport(0x1F1E, 0x0120, serial_number="OTHER", backend=backend)
    with UsbTransport(0x1F1E, 0x0120, serial_number="SIM0001", backend=backend) as found:
        assert found.name == "usb 1f1e:0120 SIM0001"
        # A string descriptor through a real control transfer.
        descriptor = found.control(0x80, 6, 0x0302, 0x0409, 255)
        assert descriptor[2:].decode("utf-16-le") == "Vision One/20"
        found.clear_halt()
