"""The Comtal Vision One/20 driver (docs/protocols/comtal.md). It talks
only through a :class:`~devices.transport.Transport`.

As on the 8-bit frame buffer, every command is idempotent and re-sent when
its reply is lost, damaged or busy; after the device has gone away the
transport is reopened and the load verified from the start. A load is
finished only when each plane's checksum and each colour map read back
match what was sent and the device reports no power loss.
"""

from __future__ import annotations

import logging
import struct
import time
import zlib
from dataclasses import dataclass

import numpy as np

from devices.comtal import protocol
from devices.comtal.protocol import Code, Mode, Status, channel_bits, plane_bits
from devices.errors import DeviceError, Disconnected, ProtocolError
from devices.exchange import Resend, exchange_with_retries, send_in_halves
from devices.framebuffer import FrameBufferDriver, checked_bytes, grey_lut

log = logging.getLogger("devices.comtal")
IDENTITY_MAP = np.arange(256, dtype=np.uint8)
RESYNC_DELAY = 0.08  # seconds before a message is sent again after a line problem
RECONNECT_TIMEOUT = 2.0  # seconds to wait for a device that went away to come back
SMALLEST_PART = 4096  # pixels: a PIXELS message that fails whole is halved down to this


@dataclass(eq=False)
class ComtalDriver(FrameBufferDriver):
    """A 24-bit Comtal Vision One/20 (red, green, blue planes, an overlay,
    a colour map per gun)."""

    driver_name = "comtal"
    width = protocol.WIDTH
    height = protocol.HEIGHT

    resync_delay: float = RESYNC_DELAY
    reconnect_timeout: float = RECONNECT_TIMEOUT

    def exchange(
        self, code: int, mode: int, data: bytes = b"", what: str = "", retries: int | None = None
    ) -> bytes:
        """Sends one message and returns its reply's data, sent again up to
        ``retries`` times (the driver's own unless given) while the line
        loses or damages it."""
        message = protocol.message(code, mode, data)
        name = what or f"code {code} mode 0x{mode:04x}"

        def send() -> bytes:
            self.transport.write(message)
            header = self.transport.read_exact(protocol.REPLY.size)
            status, echo_code, echo_mode, count, crc = protocol.parse_reply_header(header)
            body = self.transport.read_exact(count) if count else b""
            if (echo_code, echo_mode) != (code, mode):
                raise Resend(f"a reply to code {echo_code} mode 0x{echo_mode:04x}")
            if (zlib.crc32(body) if body else 0) != crc:
                raise Resend("the reply's CRC-32 does not match")
            if status in (Status.CHECKSUM, Status.BUSY):
                raise Resend("busy" if status == Status.BUSY else "the device saw a bad CRC")
            if status != Status.OK:
                label = Status(status).name if status in {s.value for s in Status} else str(status)
                raise DeviceError(f"comtal {self.transport.name}: {name} refused ({label})")
            return body

        who = f"comtal {self.transport.name}"
        tries = self.retries if retries is None else retries
        return exchange_with_retries(send, who, name, tries, self._resend, log)

    def _resend(self) -> None:
        self.resent += 1
        time.sleep(self.resync_delay)
        self._recover()

    def _recover(self) -> None:
        """Drops stale replies; if the device went away, waits up to
        ``reconnect_timeout`` for it to come back and opens it again."""
        try:
            self.transport.discard_input()
            return
        except Disconnected:
            pass
        deadline = time.monotonic() + self.reconnect_timeout
        while True:
            try:
                self.transport.reopen()
                log.info("comtal %s: connected again", self.transport.name)
                return
            except DeviceError as error:
                if time.monotonic() >= deadline:
                    log.info("comtal %s: not back (%s)", self.transport.name, error)
                    return
            time.sleep(0.05)

    # Single commands.

    def identify(self) -> str:
        return self.exchange(Code.READ, Mode.IDENTIFY, what="IDENTIFY").decode("ascii", "replace")

    def check_identity(self) -> None:
        """Refuses a device that is not a Vision One/20 of this protocol's
        version: IDENTIFY must answer exactly its identity."""
        problem = self.identity_problem(self.identify(), protocol.IDENTITY, "a Comtal")
        if problem is not None:
            raise DeviceError(problem)

    def status(self) -> protocol.DeviceStatus:
        return self.parsed(
            protocol.parse_status, self.exchange(Code.READ, Mode.STATUS, what="STATUS")
        )

    def reset(self) -> None:
        self.exchange(Code.CONTROL, Mode.RESET, what="RESET")

    def clear(self, value: int = 0) -> None:
        for plane in range(protocol.PLANES):
            self.clear_plane(plane, value if plane != protocol.OVERLAY else 0)

    def clear_plane(self, plane: int, value: int) -> None:
        self.exchange(
            Code.CONTROL, Mode.CLEAR | plane_bits(plane) | value, what=f"CLEAR plane {plane}"
        )

    def route(self, red: int, green: int, blue: int) -> None:
        """Which plane drives each gun."""
        self.exchange(Code.CONTROL, Mode.ROUTE, struct.pack("<3h", red, green, blue), what="ROUTE")

    def set_rectangle(self, plane: int, x: int, y: int, width: int, height: int) -> None:
        self.exchange(
            Code.WRITE,
            Mode.RECTANGLE | plane_bits(plane),
            protocol.rectangle_words(x, y, width, height),
            what=f"SET RECTANGLE plane {plane}",
        )

    def write_plane(self, plane: int, pixels: np.ndarray, x: int = 0, y: int = 0) -> None:
        """Writes a plane's pixels at (x, y) in one PIXELS message, halved
        where the line damages the whole message every time."""
        pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
        height, width = pixels.shape
        what = f"PIXELS plane {plane}"

        def select(top: int, left: int, rows: int, columns: int) -> None:
            self.set_rectangle(plane, x + left, y + top, columns, rows)

        def write(top: int, left: int, rows: int, columns: int, tries: int) -> None:
            part = np.ascontiguousarray(pixels[top : top + rows, left : left + columns])
            mode = Mode.PIXELS | plane_bits(plane)
            self.exchange(Code.WRITE, mode, part.tobytes(), what=what, retries=tries - 1)

        who = f"comtal {self.transport.name}"
        send_in_halves(height, width, select, write, SMALLEST_PART, self.retries, who, what, log)

    def read_plane(
        self, plane: int, x: int = 0, y: int = 0, width: int = 512, height: int = 512
    ) -> np.ndarray:
        self.set_rectangle(plane, x, y, width, height)
        data = self.exchange(
            Code.READ, Mode.READ_RECTANGLE | plane_bits(plane), what=f"READ plane {plane}"
        )
        if len(data) != width * height:
            raise ProtocolError(
                f"comtal {self.transport.name}: read {len(data)} bytes of {width * height}"
            )
        pixels: np.ndarray = np.frombuffer(data, dtype=np.uint8).reshape(height, width).copy()
        return pixels

    def plane_checksum(self, plane: int, x: int, y: int, width: int, height: int) -> int:
        self.set_rectangle(plane, x, y, width, height)
        data = self.exchange(
            Code.READ, Mode.CHECKSUM | plane_bits(plane), what=f"CHECKSUM plane {plane}"
        )
        if len(data) != 4:
            raise ProtocolError(f"comtal {self.transport.name}: a checksum of {len(data)} bytes")
        value: int = struct.unpack("<I", data)[0]
        return value

    def write_color_map(self, channel: int, values: np.ndarray) -> None:
        data = protocol.color_map_words([int(v) for v in np.asarray(values).reshape(256)])
        self.exchange(
            Code.COLOR_MAP,
            Mode.COLOR_MAP | channel_bits(channel),
            data,
            what=f"COLOR MAP {channel}",
        )

    def read_color_map(self, channel: int) -> np.ndarray:
        data = self.exchange(
            Code.READ, Mode.COLOR_MAP | channel_bits(channel), what=f"READ COLOR MAP {channel}"
        )
        if len(data) != 512:
            raise ProtocolError(f"comtal {self.transport.name}: a colour map of {len(data)} bytes")
        return np.array(struct.unpack("<256h", data), dtype=np.int64).astype(np.uint8)

    def read_back(self) -> np.ndarray:
        """The red, green and blue planes as a ``(512, 512, 3)`` picture."""
        return np.stack([self.read_plane(plane) for plane in range(3)], axis=-1)

    # Whole pictures, verified.

    def _load(
        self,
        planes: dict[int, np.ndarray],
        maps: list[np.ndarray],
        route: tuple[int, int, int],
    ) -> None:
        self.check_identity()
        self.load_verified(
            lambda: self._load_once(planes, maps, route),
            log,
        )
        log.info(
            "comtal %s: loaded and verified planes %s, routing %s",
            self.transport.name,
            sorted(planes),
            route,
        )

    def _load_once(
        self,
        planes: dict[int, np.ndarray],
        maps: list[np.ndarray],
        route: tuple[int, int, int],
    ) -> str | None:
        """One load and its verification: what was wrong, or ``None``."""
        if self.status().lost:
            self.reset()
        self.clear_plane(protocol.OVERLAY, 0)
        for plane, pixels in planes.items():
            self.write_plane(plane, pixels)
        for channel in protocol.CHANNEL_ORDER:
            self.write_color_map(channel, maps[channel])
        self.route(*route)
        status = self.status()
        if status.lost:
            return self.lost_in_load
        if status.route != route:
            return f"the video routing reads back as {status.route}"
        wrong = [
            plane
            for plane, pixels in {
                **planes,
                protocol.OVERLAY: np.zeros((512, 512), np.uint8),
            }.items()
            if self.plane_checksum(plane, 0, 0, pixels.shape[1], pixels.shape[0])
            != zlib.crc32(np.ascontiguousarray(pixels).tobytes())
        ]
        if wrong:
            return f"the checksum of plane {wrong[0]} does not match the picture sent"
        if any(not np.array_equal(self.read_color_map(c), maps[c]) for c in range(3)):
            return "a colour map read back differs"
        if self.status().lost:
            return self.lost_in_verification
        return None

    def load_image(self, rgb: np.ndarray, color_maps: np.ndarray | None = None) -> None:
        """Loads a ``(512, 512, 3)`` uint8 picture into the red, green and
        blue planes, each gun on its own plane, colour maps identity (or
        ``color_maps``, 3 x 256)."""
        rgb = checked_bytes(rgb, (512, 512, 3))
        maps = (
            [IDENTITY_MAP] * 3
            if color_maps is None
            else [np.asarray(m, np.uint8) for m in color_maps]
        )
        self._load({plane: rgb[..., plane] for plane in range(3)}, maps, (0, 1, 2))

    def show_grey(self, plane: np.ndarray, lut: np.ndarray | None = None) -> None:
        """The plane into the red plane, all three guns routed to it, every
        colour map the grey table."""
        pixels = checked_bytes(plane, (512, 512))
        table = grey_lut(lut)
        self._load({0: pixels}, [table[:, 0], table[:, 1], table[:, 2]], (0, 0, 0))
