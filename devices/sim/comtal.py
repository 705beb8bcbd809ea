"""A simulated Comtal Vision One/20: the device side of
docs/protocols/comtal.md with four 512 x 512 planes (red, green, blue,
overlay), three 256-entry colour maps, video routing, settle times, fault
injection and the video signal. :mod:`devices.sim.usb_backend` puts it
behind a pyusb backend."""

from __future__ import annotations

import struct
import threading
import time
import zlib
from collections import deque

import numpy as np

from devices.comtal import protocol
from devices.comtal.protocol import COMMAND_BITS, HEADER, Code, Mode, Status
from devices.sim.faults import Faults

INTER_TRANSFER_TIMEOUT = 0.05
COLOR_MAP_SETTLE = 1.0  # seconds per channel on the real machine
FRAME = 1 / 30


class ComtalSimulator:
    """The device: bulk OUT data in through :meth:`receive`, replies out
    through :meth:`take_reply`.

    ``time_scale`` multiplies the real machine's settle times (1 for real
    time, 0 for none)."""

    def __init__(self, faults: Faults | None = None, time_scale: float = 0.0) -> None:
        self.faults = faults or Faults()
        self.time_scale = time_scale
        self.lock = threading.Condition()
        self.frame_number = 0
        self.replies: deque[bytes] = deque()
        self._buffer = bytearray()
        self._last = 0.0
        self.absent_until = 0.0
        self._power_on()

    def _power_on(self) -> None:
        self.planes = np.zeros((protocol.PLANES, protocol.HEIGHT, protocol.WIDTH), dtype=np.uint8)
        self.color_maps = np.repeat(np.arange(256, dtype=np.uint8)[None, :], 3, axis=0)
        self.route = [0, 1, 2]
        self.rectangles = [(0, 0, protocol.WIDTH, protocol.HEIGHT)] * protocol.PLANES
        self.lost = True
        self.frame_number += 1

    @property
    def present(self) -> bool:
        return time.monotonic() >= self.absent_until

    def video(self) -> np.ndarray:
        """The three guns' drive: each gun shows its routed plane through
        its colour map; where the overlay plane is set, white."""
        with self.lock:
            guns = [self.color_maps[gun][self.planes[self.route[gun]]] for gun in range(3)]
            picture = np.stack(guns, axis=-1)
            picture[self.planes[protocol.OVERLAY] != 0] = 255
        return picture

    def receive(self, data: bytes) -> None:
        with self.lock:
            now = time.monotonic()
            data = self.faults.line(data)
            if self._buffer and now - self._last > INTER_TRANSFER_TIMEOUT:
                self._buffer.clear()
            self._last = now
            self._buffer += data
            while len(self._buffer) >= HEADER.size:
                code, mode, count, crc = HEADER.unpack_from(self._buffer)
                if (
                    code not in {c.value for c in Code}
                    or count > protocol.WIDTH * protocol.HEIGHT + 64
                ):
                    self._buffer.clear()  # lost framing: wait for the next message
                    return
                if len(self._buffer) < HEADER.size + count:
                    return
                body = bytes(self._buffer[HEADER.size : HEADER.size + count])
                del self._buffer[: HEADER.size + count]
                self._message(code, mode, body, crc)
            self.lock.notify_all()

    def take_reply(self, timeout: float) -> bytes | None:
        with self.lock:
            if not self.replies:
                self.lock.wait_for(lambda: bool(self.replies), timeout)
            return self.replies.popleft() if self.replies else None

    def _answer(self, status: int, code: int, mode: int, data: bytes = b"") -> None:
        self.replies.append(protocol.reply(status, code, mode, data))

    def _message(self, code: int, mode: int, data: bytes, crc: int) -> None:
        faults = self.faults
        if faults.happens(faults.ignore_command):
            return
        if faults.happens(faults.power_cycle):
            self._power_on()
            self._buffer.clear()
            return
        if faults.happens(faults.disconnect):
            self.absent_until = time.monotonic() + faults.outage
            self._buffer.clear()
            return
        if faults.happens(faults.busy):
            self._answer(Status.BUSY, code, mode)
            return
        if (zlib.crc32(data) if data else 0) != crc:
            self._answer(Status.CHECKSUM, code, mode)
            return
        try:
            answer = self._execute(code, mode, data)
        except _Refused as refusal:
            self._answer(refusal.status, code, mode)
            return
        if faults.happens(faults.lose_reply):
            return
        self._answer(Status.OK, code, mode, answer)

    def _execute(self, code: int, mode: int, data: bytes) -> bytes:
        command, plane, channel = mode & COMMAND_BITS, (mode >> 11) & 3, (mode >> 8) & 3
        rest = mode & ~(COMMAND_BITS | 0x1800)

        def need(size: int, unused_bits: int = 0) -> None:
            if len(data) != size or rest & ~unused_bits:
                raise _Refused(Status.BAD_LENGTH if len(data) != size else Status.UNKNOWN)

        def rectangle_block() -> np.ndarray:
            x, y, width, height = self.rectangles[plane]
            block: np.ndarray = self.planes[plane, y : y + height, x : x + width]
            return block

        if code == Code.WRITE and command == Mode.RECTANGLE:
            need(8)
            x, y, width, height = protocol.rectangle_from_words(data)
            if width < 1 or height < 1 or x < 0 or y < 0 or x + width > 512 or y + height > 512:
                raise _Refused(Status.OUT_OF_RANGE)
            self.rectangles[plane] = (x, y, width, height)
            return b""
        if code == Code.WRITE and command == Mode.PIXELS:
            x, y, width, height = self.rectangles[plane]
            need(width * height)
            rectangle_block()[...] = np.frombuffer(data, dtype=np.uint8).reshape(height, width)
            self.frame_number += 1
            return b""
        if code == Code.COLOR_MAP and command == Mode.COLOR_MAP and plane == 0:
            need(512, 0x0300)
            if channel > 2:
                raise _Refused(Status.OUT_OF_RANGE)
            values = np.array(struct.unpack("<256h", data))
            if values.min() < 0 or values.max() > 255:
                raise _Refused(Status.OUT_OF_RANGE)
            self.color_maps[channel] = values.astype(np.uint8)
            self.frame_number += 1
            self._settle(COLOR_MAP_SETTLE)
            return b""
        if code == Code.CONTROL and mode == Mode.RESET:
            need(0)
            self._power_on()
            self.lost = False
            return b""
        if code == Code.CONTROL and mode == Mode.ROUTE:
            need(6)
            route = list(struct.unpack("<3h", data))
            if any(not 0 <= r <= 2 for r in route):
                raise _Refused(Status.OUT_OF_RANGE)
            self.route = route
            self.frame_number += 1
            self._settle(FRAME)
            return b""
        if code == Code.CONTROL and command == Mode.CLEAR:
            need(0, 0xFF)
            self.planes[plane] = mode & 0xFF
            self.frame_number += 1
            self._settle(FRAME)
            return b""
        if code == Code.READ and command == Mode.READ_RECTANGLE:
            need(0)
            return np.ascontiguousarray(rectangle_block()).tobytes()
        if code == Code.READ and command == Mode.CHECKSUM:
            need(0)
            return struct.pack("<I", zlib.crc32(np.ascontiguousarray(rectangle_block()).tobytes()))
        if code == Code.READ and command == Mode.COLOR_MAP and plane == 0:
            need(0, 0x0300)
            if channel > 2:
                raise _Refused(Status.OUT_OF_RANGE)
            return struct.pack("<256h", *self.color_maps[channel].tolist())
        if code == Code.READ and mode == Mode.STATUS:
            return struct.pack("<8h", int(self.lost), 512, 512, protocol.PLANES, *self.route, 0)
        if code == Code.READ and mode == Mode.IDENTIFY:
            return protocol.IDENTITY.encode("ascii")
        raise _Refused(Status.UNKNOWN)

    def _settle(self, seconds: float) -> None:
        if self.time_scale > 0:
            self.lock.release()
            try:
                time.sleep(seconds * self.time_scale)
            finally:
                self.lock.acquire()


class _Refused(Exception):
    def __init__(self, status: Status) -> None:
        super().__init__(status.name)
        self.status = status
