"""A pyusb backend that presents simulated USB devices (the Comtal), so
that the unchanged USB transport finds them with ``usb.core.find`` and
talks to them with real bulk and control transfers.

It implements the parts of ``usb.backend.IBackend`` a bulk device needs:
enumeration, device, configuration, interface and endpoint descriptors,
string descriptors (GET_DESCRIPTOR control requests), configuration and
interface claiming, bulk OUT and IN with timeouts, clear halt and reset.
A simulated disconnect makes the device vanish from enumeration and every
transfer fail with ENODEV, as a real unplugged device does.
"""

from __future__ import annotations

import array
import struct
from dataclasses import dataclass, field
from typing import Any

import usb.backend
import usb.core

from devices.comtal import protocol
from devices.sim.comtal import ComtalSimulator

ENODEV, ETIMEDOUT = 19, 110
BULK_OUT, BULK_IN = 0x01, 0x81


@dataclass
class _Descriptor:
    fields: dict[str, Any] = field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        try:
            return self.fields[name]
        except KeyError:
            raise AttributeError(name) from None


def _descriptor(length: int, kind: int, **fields: Any) -> _Descriptor:
    """A descriptor of ``length`` bytes and type ``kind`` (USB 2.0, 9.6)
    with no class- or vendor-specific descriptors after it."""
    return _Descriptor(
        {"bLength": length, "bDescriptorType": kind, **fields, "extra_descriptors": []}
    )


# One configuration (self-powered, 100 mA) of one vendor-specific interface
# with two bulk endpoints of 512 bytes.
CONFIGURATION = _descriptor(
    9,
    2,
    wTotalLength=32,
    bNumInterfaces=1,
    bConfigurationValue=1,
    iConfiguration=0,
    bmAttributes=0xC0,
    bMaxPower=50,
)
INTERFACE = _descriptor(
    9,
    4,
    bInterfaceNumber=0,
    bAlternateSetting=0,
    bNumEndpoints=2,
    bInterfaceClass=0xFF,
    bInterfaceSubClass=0,
    bInterfaceProtocol=0,
    iInterface=0,
)
ENDPOINTS = tuple(
    _descriptor(
        7,
        5,
        bEndpointAddress=address,
        bmAttributes=2,
        wMaxPacketSize=512,
        bInterval=0,
        bRefresh=0,
        bSynchAddress=0,
    )
    for address in (BULK_OUT, BULK_IN)
)


class SimulatedUsbBackend(usb.backend.IBackend):  # type: ignore[misc]
    """A backend holding one simulated Comtal (``self.device``)."""

    def __init__(
        self, device: ComtalSimulator | None = None, serial_number: str = "SIM0001"
    ) -> None:
        self.device = device or ComtalSimulator()
        self.strings = {
            1: "Comtal (simulated by portray)",
            2: "Vision One/20",
            3: serial_number,
        }
        self.configuration = 0
        self.claimed: set[int] = set()
        self.halted: set[int] = set()

    # Enumeration and descriptors.

    def enumerate_devices(self) -> list[str]:
        return ["comtal"] if self.device.present else []

    def get_device_descriptor(self, dev: str) -> _Descriptor:
        return _Descriptor(
            {
                "bLength": 18,
                "bDescriptorType": 1,
                "bcdUSB": 0x0200,
                "bDeviceClass": 0xFF,
                "bDeviceSubClass": 0,
                "bDeviceProtocol": 0,
                "bMaxPacketSize0": 64,
                "idVendor": protocol.VENDOR_ID,
                "idProduct": protocol.PRODUCT_ID,
                "bcdDevice": 0x0100,
                "iManufacturer": 1,
                "iProduct": 2,
                "iSerialNumber": 3,
                "bNumConfigurations": 1,
                "address": 7,
                "bus": 1,
                "port_number": 1,
                "port_numbers": (1,),
                "speed": 3,  # high speed
            }
        )

    def get_configuration_descriptor(self, dev: str, config: int) -> _Descriptor:
        if config != 0:
            raise IndexError("one configuration")
        return CONFIGURATION

    def get_interface_descriptor(self, dev: str, intf: int, alt: int, config: int) -> _Descriptor:
        if config != 0 or intf != 0 or alt != 0:
            raise IndexError("one interface, one alternate setting")
        return INTERFACE

    def get_endpoint_descriptor(
        self, dev: str, ep: int, intf: int, alt: int, config: int
    ) -> _Descriptor:
        if ep not in (0, 1):
            raise IndexError("two endpoints")
        return ENDPOINTS[ep]

    # Handles, configuration, interfaces.

    def _check(self) -> None:
        if not self.device.present:
            raise usb.core.USBError("No such device (it may have been disconnected)", -4, ENODEV)

    def open_device(self, dev: str) -> str:
        self._check()
        return "handle"

    def close_device(self, dev_handle: str) -> None:
        self.claimed.clear()

    def set_configuration(self, dev_handle: str, config_value: int) -> None:
        self._check()
        self.configuration = config_value

    def get_configuration(self, dev_handle: str) -> int:
        self._check()
        return self.configuration

    def set_interface_altsetting(self, dev_handle: str, intf: int, altsetting: int) -> None:
        self._check()

    def claim_interface(self, dev_handle: str, intf: int) -> None:
        self._check()
        self.claimed.add(intf)

    def release_interface(self, dev_handle: str, intf: int) -> None:
        self.claimed.discard(intf)

    def is_kernel_driver_active(self, dev_handle: str, intf: int) -> bool:
        return False

    # Transfers.

    def bulk_write(self, dev_handle: str, ep: int, intf: int, data: Any, timeout: int) -> int:
        self._check()
        if ep != BULK_OUT or intf not in self.claimed:
            raise usb.core.USBError("Pipe error", -9, 32)
        payload = bytes(data)
        self.device.receive(payload)
        return len(payload)

    def bulk_read(
        self, dev_handle: str, ep: int, intf: int, buff: array.array[int], timeout: int
    ) -> int:
        self._check()
        if ep != BULK_IN or intf not in self.claimed:
            raise usb.core.USBError("Pipe error", -9, 32)
        packet = self.device.take_reply(timeout / 1000 if timeout else 5.0)
        self._check()
        if packet is None:
            raise usb.core.USBTimeoutError("Operation timed out", -7, ETIMEDOUT)
        if len(packet) > len(buff):
            # The rest waits for the next read, as a real IN pipe would.
            self.device.replies.appendleft(packet[len(buff) :])
            packet = packet[: len(buff)]
        buff[: len(packet)] = array.array("B", packet)
        return len(packet)

    def ctrl_transfer(
        self,
        dev_handle: str,
        bmRequestType: int,
        bRequest: int,
        wValue: int,
        wIndex: int,
        data: Any,
        timeout: int,
    ) -> int:
        self._check()
        if bmRequestType == 0x80 and bRequest == 6 and wValue >> 8 == 3:
            index = wValue & 0xFF
            if index == 0:
                descriptor = struct.pack("<BBH", 4, 3, 0x0409)
            elif index in self.strings:
                text = self.strings[index].encode("utf-16-le")
                descriptor = struct.pack("<BB", 2 + len(text), 3) + text
            else:
                raise usb.core.USBError("Pipe error", -9, 32)
            count = min(len(descriptor), len(data))
            data[:count] = array.array("B", descriptor[:count])
            return count
        raise usb.core.USBError("Pipe error (unsupported request)", -9, 32)

    def clear_halt(self, dev_handle: str, ep: int) -> None:
        self._check()
        self.halted.discard(ep)

    def reset_device(self, dev_handle: str) -> None:
        self._check()
