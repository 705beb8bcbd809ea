"""A simulated 8-bit CLUT frame buffer: the device side of
docs/protocols/fb8.md, with memory, lookup table, write mask, the line's
transfer time, settle times, fault injection and the video signal.

:class:`Fb8Simulator` is the device logic (bytes in, bytes out);
:class:`PtyServer` puts it behind a real pseudo-terminal so that the serial
driver, pyserial's miniterm or any terminal program can talk to it.
"""

from __future__ import annotations

import struct
import threading
import time
import zlib
from collections.abc import Callable

import numpy as np

from devices.fb8 import protocol
from devices.fb8.protocol import ACK, NAK, SOH, Opcode, Refusal
from devices.framebuffer import GREY_RAMP
from devices.packbits import decode_rows
from devices.sim.faults import Faults
from devices.sim.pty import PtyLink

# A packet not completed within this many seconds of silence is dropped.
INTER_BYTE_TIMEOUT = 0.05
# The lookup table changes at the next vertical blank (60 Hz).
LUT_SETTLE = 1 / 60


class Fb8Simulator:
    """The device. Feed it what arrives on the line; it calls ``send``
    with what it answers.

    Parameters
    ----------
    send
        Called with each reply's bytes.
    faults
        Fault injection (none by default).
    baudrate
        When set, replies are paced at the line's rate (10 bits per byte)
        and settle times are real; ``None`` answers at once (tests).
    """

    def __init__(
        self,
        send: Callable[[bytes], None],
        faults: Faults | None = None,
        baudrate: int | None = None,
    ) -> None:
        self.send_raw = send
        self.faults = faults or Faults()
        self.baudrate = baudrate
        self.lock = threading.Lock()
        self.frame_number = 0
        self._power_on()
        self.lost = True  # a device just switched on has no picture
        self._buffer = bytearray()
        self._last_byte = 0.0
        self._deaf_until = 0.0

    def _power_on(self) -> None:
        self.memory = np.zeros((protocol.HEIGHT, protocol.WIDTH), dtype=np.uint8)
        self.lut = GREY_RAMP.copy()
        self.mask = 0xFF
        self.x = self.y = 0
        self.lost = True
        self.frame_number += 1

    # The video signal.

    def video(self) -> np.ndarray:
        """What the monitor shows: memory through the lookup table."""
        with self.lock:
            result: np.ndarray = self.lut[self.memory]
        return result

    # Bytes in.

    def receive(self, data: bytes) -> None:
        """Bytes as they arrive on the line (possibly damaged by faults)."""
        if self.baudrate:
            # The bytes took this long to arrive on the real line.
            time.sleep(len(data) * 10 / self.baudrate)
        now = time.monotonic()
        if now < self._deaf_until:
            return
        data = self.faults.line(data)
        if self._buffer and now - self._last_byte > INTER_BYTE_TIMEOUT:
            self._buffer.clear()  # an incomplete packet, abandoned
        self._last_byte = now
        self._buffer += data
        self._parse()

    def _parse(self) -> None:
        while self._buffer:
            first = self._buffer[0]
            if first == SOH:
                if len(self._buffer) < 4:
                    return
                opcode, length = struct.unpack(">BH", self._buffer[1:4])
                if length > protocol.LARGEST_PAYLOAD:
                    del self._buffer[0]  # not a real header: resynchronise
                    continue
                if len(self._buffer) < 4 + length + 2:
                    return
                body = bytes(self._buffer[1 : 4 + length])
                (check,) = struct.unpack(">H", self._buffer[4 + length : 6 + length])
                del self._buffer[: 6 + length]
                if check != protocol.crc16(body):
                    self._send(protocol.reply(NAK, opcode, bytes((Refusal.CHECKSUM,))))
                    continue
                self._command(opcode, body[3:])
            elif 0x20 < first < 0x7F and chr(first).isalpha():
                end = next((i for i, b in enumerate(self._buffer) if b in (0x0D, 0x0A)), -1)
                if end < 0:
                    if len(self._buffer) > 80:
                        self._buffer.clear()
                    return
                line = bytes(self._buffer[:end]).decode("ascii", "replace")
                del self._buffer[: end + 1]
                if end > 80:
                    continue  # longer than a text line may be: discarded
                self._send(self._text_command(line).encode("ascii") + b"\r\n")
            else:
                del self._buffer[0]  # noise, LF, or the tail of a damaged packet

    def _send(self, data: bytes) -> None:
        if self.baudrate:
            time.sleep(len(data) * 10 / self.baudrate)
        self.send_raw(data)

    # Commands.

    def _command(self, opcode: int, payload: bytes) -> None:
        faults = self.faults
        if faults.happens(faults.ignore_command):
            return
        if faults.happens(faults.power_cycle):
            with self.lock:
                self._power_on()
            return
        if faults.happens(faults.disconnect):
            self._deaf_until = time.monotonic() + faults.outage
            self._buffer.clear()
            return
        if faults.happens(faults.busy):
            self._send(protocol.reply(NAK, opcode, bytes((Refusal.BUSY,))))
            return
        try:
            with self.lock:
                answer = self._execute(opcode, payload)
        except _Refused as refusal:
            self._send(protocol.reply(NAK, opcode, bytes((refusal.code,))))
            return
        if faults.happens(faults.lose_reply):
            return
        self._send(protocol.reply(ACK, opcode, answer))

    def _execute(self, opcode: int, payload: bytes) -> bytes:
        def need(size: int) -> None:
            if len(payload) != size:
                raise _Refused(Refusal.BAD_LENGTH)

        def region() -> tuple[int, int, int, int]:
            x, y, rows, columns = struct.unpack(">HHHH", payload[:8])
            if (
                rows < 1
                or columns < 1
                or x + columns > protocol.WIDTH
                or y + rows > protocol.HEIGHT
            ):
                raise _Refused(Refusal.OUT_OF_RANGE)
            return x, y, rows, columns

        if opcode == Opcode.IDENT:
            need(0)
            return protocol.IDENTITY.encode("ascii")
        if opcode == Opcode.STATUS:
            need(0)
            return struct.pack(
                ">BBHH", protocol.STATUS_LOST if self.lost else 0, self.mask, self.x, self.y
            )
        if opcode == Opcode.RESET:
            need(0)
            self._power_on()
            self.lost = False
            return b""
        if opcode == Opcode.MOVABS:
            need(4)
            x, y = struct.unpack(">HH", payload)
            if x >= protocol.WIDTH or y >= protocol.HEIGHT:
                raise _Refused(Refusal.OUT_OF_RANGE)
            self.x, self.y = x, y
            return b""
        if opcode == Opcode.WRMASK:
            need(1)
            self.mask = payload[0]
            return b""
        if opcode == Opcode.FLOOD:
            need(1)
            self._write(0, 0, np.full(self.memory.shape, payload[0], dtype=np.uint8))
            self._settle(LUT_SETTLE)
            return b""
        if opcode == Opcode.LUT8:
            need(4)
            self.lut[payload[0]] = list(payload[1:4])
            self._lut_changed()
            return b""
        if opcode == Opcode.LUTRMP:
            need(8)
            first, last = payload[0], payload[1]
            if last < first:
                raise _Refused(Refusal.OUT_OF_RANGE)
            low = np.frombuffer(payload[2:5], dtype=np.uint8).astype(float)
            high = np.frombuffer(payload[5:8], dtype=np.uint8).astype(float)
            for index in range(first, last + 1):
                share = 0.0 if last == first else (index - first) / (last - first)
                self.lut[index] = np.floor(low + (high - low) * share + 0.5).astype(np.uint8)
            self._lut_changed()
            return b""
        if opcode == Opcode.LUTBLK:
            if len(payload) < 4 or (len(payload) - 1) % 3:
                raise _Refused(Refusal.BAD_LENGTH)
            first, count = payload[0], (len(payload) - 1) // 3
            if first + count > 256:
                raise _Refused(Refusal.OUT_OF_RANGE)
            self.lut[first : first + count] = np.frombuffer(payload[1:], dtype=np.uint8).reshape(
                count, 3
            )
            self._lut_changed()
            return b""
        if opcode in (Opcode.PIXELS, Opcode.RUNS):
            if len(payload) < 4:
                raise _Refused(Refusal.BAD_LENGTH)
            rows, columns = struct.unpack(">HH", payload[:4])
            if (
                rows < 1
                or columns < 1
                or self.x + columns > protocol.WIDTH
                or self.y + rows > protocol.HEIGHT
            ):
                raise _Refused(Refusal.OUT_OF_RANGE)
            data = payload[4:]
            if opcode == Opcode.RUNS:
                try:
                    data = decode_rows(data, columns, rows)
                except ValueError:
                    raise _Refused(Refusal.BAD_LENGTH) from None
            if len(data) != rows * columns:
                raise _Refused(Refusal.BAD_LENGTH)
            self._write(self.x, self.y, np.frombuffer(data, dtype=np.uint8).reshape(rows, columns))
            return b""
        if opcode == Opcode.READ:
            need(8)
            x, y, rows, columns = region()
            if rows * columns > protocol.BLOCK_PIXELS:
                raise _Refused(Refusal.OUT_OF_RANGE)
            return self.memory[y : y + rows, x : x + columns].tobytes()
        if opcode == Opcode.READLUT:
            need(0)
            table: bytes = self.lut.tobytes()
            return table
        if opcode == Opcode.CHECKSUM:
            need(8)
            x, y, rows, columns = region()
            block = np.ascontiguousarray(self.memory[y : y + rows, x : x + columns])
            return struct.pack(">I", zlib.crc32(block.tobytes()))
        raise _Refused(Refusal.UNKNOWN_OPCODE)

    def _write(self, x: int, y: int, block: np.ndarray) -> None:
        rows, columns = block.shape
        target = self.memory[y : y + rows, x : x + columns]
        if self.mask == 0xFF:
            target[...] = block
        else:
            target[...] = (target & ~np.uint8(self.mask)) | (block & np.uint8(self.mask))
        self.frame_number += 1

    def _lut_changed(self) -> None:
        self.frame_number += 1
        self._settle(LUT_SETTLE)

    def _settle(self, seconds: float) -> None:
        if self.baudrate:
            time.sleep(seconds)

    def _text_command(self, line: str) -> str:
        words = line.strip().upper().split()
        if not words:
            return "ERR empty command"
        with self.lock:
            if words == ["ID"]:
                return protocol.IDENTITY
            if words == ["STATUS"]:
                return f"READY LOST={int(self.lost)} MASK={self.mask:02X} X={self.x} Y={self.y}"
            if words == ["RESET"]:
                self._power_on()
                self.lost = False
                return "OK"
            if words[0] == "READ":
                if len(words) != 3:
                    return "ERR expected READ x y with whole numbers"
                try:
                    x, y = int(words[1]), int(words[2])
                except ValueError:
                    return "ERR expected READ x y with whole numbers"
                if not (0 <= x < protocol.WIDTH and 0 <= y < protocol.HEIGHT):
                    return "ERR x and y must be 0 to 511"
                value = int(self.memory[y, x])
                red, green, blue = (int(v) for v in self.lut[value])
                return f"PIXEL {x} {y} {value} RGB {red} {green} {blue}"
        return f"ERR unknown command {words[0]!r}: expected ID, STATUS, RESET or READ x y"


class _Refused(Exception):
    def __init__(self, code: Refusal) -> None:
        super().__init__(code.name)
        self.code = code


class PtyServer(PtyLink):
    """The 8-bit frame buffer simulator behind a pseudo-terminal; ``port``
    is the path to open (e.g. ``/dev/pts/7``), ``device`` the simulator."""

    def __init__(self, faults: Faults | None = None, baudrate: int | None = None) -> None:
        super().__init__(lambda send: Fb8Simulator(send, faults, baudrate))
