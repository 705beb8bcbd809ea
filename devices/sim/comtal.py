"""A simulated Comtal Vision One/20: the device side of
docs/protocols/comtal.md with four 512 x 512 planes (red, green, blue,
overlay), three 256-entry colour maps, video routing, settle times, fault
injection and the video signal. :mod:`devices.sim.usb_backend` puts it
behind a pyusb backend."""

from __future__ import annotations

import math
import struct
import threading
import time
import zlib
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from devices.comtal import protocol
from devices.comtal.protocol import COMMAND_BITS, HEADER, Code, Mode, Status
from devices.sim.faults import Faults
from devices.sim.pty import PtyLink

INTER_TRANSFER_TIMEOUT = 0.05
KNOWN_CODES = frozenset(code.value for code in Code)
COLOR_MAP_SETTLE = 1.0  # seconds per channel on the real machine
FRAME = 1 / 30


class ComtalSimulator:
    """The device: bulk OUT data in through :meth:`receive`, replies out
    through :meth:`take_reply`.

    ``time_scale`` multiplies the real machine's settle times (1 for real
    time, 0 for none)."""

    def __init__(
        self,
        faults: Faults | None = None,
        time_scale: float = 0.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.faults = faults or Faults()
        self.time_scale = time_scale
        self.clock = clock
        self.lock = threading.Condition()
        self.frame_number = 0
        self.replies: deque[bytes] = deque()
        self._buffer = bytearray()
        self._last = -math.inf
        self._discarding = False
        self.absent_until = -math.inf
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
        return self.clock() >= self.absent_until

    def video(self) -> np.ndarray:
        """The three guns' drive: each gun shows its routed plane through
        its colour map; where the overlay plane is set, white."""
        with self.lock:
            guns = [self.color_maps[gun][self.planes[self.route[gun]]] for gun in range(3)]
            picture = np.stack(guns, axis=-1)
            picture[self.planes[protocol.OVERLAY] != 0] = 255
        return picture

    def receive(self, data: bytes, arrived: float | None = None) -> None:
        """A bulk OUT transfer (or, served on a pseudo-terminal, a chunk of
        the byte stream) that arrived at ``arrived`` (default now)."""
        with self.lock:
            now = self.clock() if arrived is None else arrived
            data = self.faults.line(data)
            if now - self._last > INTER_TRANSFER_TIMEOUT:
                # After silence: an incomplete message is abandoned, and a
                # message begins.
                self._buffer.clear()
                self._discarding = False
            self._last = now
            if not self._discarding:
                self._buffer += data
            while len(self._buffer) >= HEADER.size:
                code, mode, count, crc = HEADER.unpack_from(self._buffer)
                if code not in KNOWN_CODES or count > protocol.LARGEST_DATA:
                    # Framing is lost: nothing is a message until silence.
                    self._buffer.clear()
                    self._discarding = True
                    break
                if len(self._buffer) < HEADER.size + count:
                    break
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
        fault = faults.command_fault()
        if fault == "power_cycle":
            self._power_on()
            self._buffer.clear()
        elif fault == "disconnect":
            self.absent_until = self.clock() + faults.outage
            self._buffer.clear()
        elif fault == "busy":
            self._answer(Status.BUSY, code, mode)
        if fault is not None:
            return  # the command is lost, or refused as busy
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
        """Checked in the documented order: the command (2), its data's
        length (3), its values (4)."""
        command = COMMANDS.get((code, mode & COMMAND_BITS))
        if command is None or mode & ~(COMMAND_BITS | command.fields):
            raise _Refused(Status.UNKNOWN)
        plane, channel = (mode >> 11) & 3, (mode >> 8) & 3
        _, _, width, height = self.rectangles[plane]
        size = width * height if command.data == PIXEL_DATA else command.data
        if len(data) != size:
            raise _Refused(Status.BAD_LENGTH)
        if command.fields & CHANNEL_FIELD and channel > 2:
            raise _Refused(Status.OUT_OF_RANGE)
        handler: Callable[[ComtalSimulator, int, int, int, bytes], bytes] = command.handler
        return handler(self, mode, plane, channel, data)

    def _set_rectangle(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        x, y, width, height = protocol.rectangle_from_words(data)
        if width < 1 or height < 1 or x < 0 or y < 0 or x + width > 512 or y + height > 512:
            raise _Refused(Status.OUT_OF_RANGE)
        self.rectangles[plane] = (x, y, width, height)
        return b""

    def _rectangle_block(self, plane: int) -> np.ndarray:
        x, y, width, height = self.rectangles[plane]
        block: np.ndarray = self.planes[plane, y : y + height, x : x + width]
        return block

    def _pixels(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        block = self._rectangle_block(plane)
        block[...] = np.frombuffer(data, dtype=np.uint8).reshape(block.shape)
        self.frame_number += 1
        return b""

    def _color_map(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        values = np.array(struct.unpack("<256h", data))
        if values.min() < 0 or values.max() > 255:
            raise _Refused(Status.OUT_OF_RANGE)
        self.color_maps[channel] = values.astype(np.uint8)
        self.frame_number += 1
        self._settle(COLOR_MAP_SETTLE)
        return b""

    def _reset(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        self._power_on()
        self.lost = False
        return b""

    def _route(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        route = list(struct.unpack("<3h", data))
        if any(not 0 <= r <= 2 for r in route):
            raise _Refused(Status.OUT_OF_RANGE)
        self.route = route
        self.frame_number += 1
        self._settle(FRAME)
        return b""

    def _clear(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        self.planes[plane] = mode & 0xFF
        self.frame_number += 1
        self._settle(FRAME)
        return b""

    def _read_rectangle(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        return np.ascontiguousarray(self._rectangle_block(plane)).tobytes()

    def _checksum(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        block = np.ascontiguousarray(self._rectangle_block(plane))
        return struct.pack("<I", zlib.crc32(block.tobytes()))

    def _read_color_map(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        return struct.pack("<256h", *self.color_maps[channel].tolist())

    def _status(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        return struct.pack("<8h", int(self.lost), 512, 512, protocol.PLANES, *self.route, 0)

    def _identify(self, mode: int, plane: int, channel: int, data: bytes) -> bytes:
        return protocol.IDENTITY.encode("ascii")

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


PLANE_FIELD, CHANNEL_FIELD, VALUE_FIELD = 0x1800, 0x0300, 0x00FF
PIXEL_DATA = -1  # the data of PIXELS is the current rectangle's size


@dataclass(frozen=True)
class _Command:
    """A command: the mode-word fields it uses (every other bit below the
    command field must be 0), its data's size, and what it does."""

    fields: int
    data: int
    handler: Callable[..., bytes]


COMMANDS: dict[tuple[int, int], _Command] = {
    (Code.WRITE, Mode.RECTANGLE): _Command(PLANE_FIELD, 8, ComtalSimulator._set_rectangle),
    (Code.WRITE, Mode.PIXELS): _Command(PLANE_FIELD, PIXEL_DATA, ComtalSimulator._pixels),
    (Code.COLOR_MAP, Mode.COLOR_MAP): _Command(CHANNEL_FIELD, 512, ComtalSimulator._color_map),
    (Code.CONTROL, Mode.RESET): _Command(0, 0, ComtalSimulator._reset),
    (Code.CONTROL, Mode.ROUTE): _Command(0, 6, ComtalSimulator._route),
    (Code.CONTROL, Mode.CLEAR): _Command(PLANE_FIELD | VALUE_FIELD, 0, ComtalSimulator._clear),
    (Code.READ, Mode.READ_RECTANGLE): _Command(PLANE_FIELD, 0, ComtalSimulator._read_rectangle),
    (Code.READ, Mode.CHECKSUM): _Command(PLANE_FIELD, 0, ComtalSimulator._checksum),
    (Code.READ, Mode.COLOR_MAP): _Command(CHANNEL_FIELD, 0, ComtalSimulator._read_color_map),
    (Code.READ, Mode.STATUS): _Command(0, 0, ComtalSimulator._status),
    (Code.READ, Mode.IDENTIFY): _Command(0, 0, ComtalSimulator._identify),
}


class ComtalLine:
    """The Comtal on a byte stream instead of USB: what arrives is the bulk
    OUT data, what it sends the bulk IN data (docs/protocols/comtal.md,
    "Served on a pseudo-terminal"). While the simulated device is away
    (the ``disconnect`` fault) what arrives is lost."""

    def __init__(self, send: Callable[[bytes], None], device: ComtalSimulator) -> None:
        self.send = send
        self.device = device

    def receive(self, data: bytes, arrived: float | None = None) -> None:
        if not self.device.present:
            return
        self.device.receive(data, arrived)
        while self.device.replies:
            self.send(self.device.replies.popleft())


class ComtalPtyServer(PtyLink):
    """The Comtal simulator behind a pseudo-terminal; ``device`` is the
    :class:`ComtalLine`, ``device.device`` the simulator."""

    def __init__(self, faults: Faults | None = None, time_scale: float = 0.0) -> None:
        super().__init__(lambda send: ComtalLine(send, ComtalSimulator(faults, time_scale)))
