"""A simulated 8-bit CLUT frame buffer: the device side of
docs/protocols/fb8.md, with memory, lookup table, write mask, the line's
transfer time, settle times, fault injection and the video signal.

:class:`Fb8Simulator` is the device logic (bytes in, bytes out);
:class:`PtyServer` puts it behind a real pseudo-terminal so that the serial
driver, pyserial's miniterm or any terminal program can talk to it.
"""

from __future__ import annotations

import math
import re
import struct
import threading
import time
import zlib
from collections.abc import Callable

import numpy as np

from devices.fb8 import protocol
from devices.fb8.protocol import ACK, NAK, SOH, Opcode, Refusal
from devices.framebuffer import grey_ramp
from devices.packbits import decode_rows
from devices.sim.faults import Faults
from devices.sim.pty import PtyLink

# A packet not completed within this many seconds of silence is dropped.
INTER_BYTE_TIMEOUT = 0.05
# The lookup table changes at the next vertical blank (60 Hz).
LUT_SETTLE = 1 / 60
# The longest text line; the bytes a text line may hold (printable ASCII).
TEXT_LIMIT = 80
PRINTABLE = re.compile(rb"[\x20-\x7e]*")
# What may begin a command (SOH or a letter), and what ends a text line
# (CR or LF; SOH abandons it, for a packet begins).
COMMAND_START = re.compile(rb"[\x01A-Za-z]")
TEXT_END = re.compile(rb"[\x01\r\n]")
# Commands answered even while the device is busy.
ALWAYS_ANSWERED = (Opcode.IDENT, Opcode.STATUS)


class Fb8Simulator:
    """The device. Feed it what arrives on the line; it calls ``send``
    with what it answers. Nothing on the line makes it raise: every byte
    stream gets the answers docs/protocols/fb8.md gives.

    Parameters
    ----------
    send
        Called with each reply's bytes.
    faults
        Fault injection (none by default).
    baudrate
        When set, input and replies take their time on the line (10 bits
        per byte) and settle times are real; ``None`` answers at once.
    clock
        The time in seconds (``time.monotonic``; tests pass their own to
        let the inter-byte timeout pass without waiting).
    """

    def __init__(
        self,
        send: Callable[[bytes], None],
        faults: Faults | None = None,
        baudrate: int | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.send_raw = send
        self.faults = faults or Faults()
        self.baudrate = baudrate
        self.clock = clock
        self.lock = threading.Lock()
        self.frame_number = 0
        self._power_on()
        self._buffer = bytearray()
        # When the last byte received had finished arriving, on the line.
        self._line_free = -math.inf
        self._deaf_until = -math.inf
        self.busy_until = -math.inf

    def _power_on(self) -> None:
        self.memory = np.zeros((protocol.HEIGHT, protocol.WIDTH), dtype=np.uint8)
        self.lut = grey_ramp()
        self.mask = 0xFF
        self.x = self.y = 0
        self.lost = True  # a device just switched on has no picture
        self.frame_number += 1

    @property
    def busy(self) -> bool:
        return self.clock() < self.busy_until

    # The video signal.

    def video(self) -> np.ndarray:
        """What the monitor shows: memory through the lookup table."""
        with self.lock:
            result: np.ndarray = self.lut[self.memory]
        return result

    # Bytes in.

    def receive(self, data: bytes, arrived: float | None = None) -> None:
        """Bytes as they arrive on the line (possibly damaged by faults);
        ``arrived`` is when they began to arrive (default: now)."""
        byte_time = 10 / self.baudrate if self.baudrate else 0.0
        # Bytes sent while earlier ones are still on the wire follow them
        # without a gap: only silence on the line counts as one.
        start = max(self.clock() if arrived is None else arrived, self._line_free)
        gap = start - self._line_free
        self._line_free = start + len(data) * byte_time
        if start < self._deaf_until:
            return
        if self._buffer[:1] == bytes((SOH,)) and gap > INTER_BYTE_TIMEOUT:
            self._buffer.clear()  # an incomplete packet, abandoned
        if byte_time:
            self._wait_until(self._line_free)
        self._buffer += self.faults.line(data)
        self._parse()

    def _wait_until(self, moment: float) -> None:
        delay = moment - self.clock()
        if delay > 0:
            time.sleep(delay)

    def _parse(self) -> None:
        buffer = self._buffer
        while buffer:
            first = buffer[0]
            if first == SOH:
                if not self._take_packet():
                    return
            elif 0x41 <= first <= 0x5A or 0x61 <= first <= 0x7A:
                if not self._take_text_line():
                    return
            else:
                # Noise, a stray LF, the tail of a damaged packet: skipped.
                found = COMMAND_START.search(buffer)
                del buffer[: found.start() if found else len(buffer)]

    def _take_packet(self) -> bool:
        """Executes the packet at the start of the buffer; False while it
        is incomplete."""
        buffer = self._buffer
        if len(buffer) < 4:
            return False
        opcode, length = struct.unpack_from(">BH", buffer, 1)
        if length > protocol.LARGEST_PAYLOAD:
            del buffer[0]  # not a real header: resynchronise
            return True
        if len(buffer) < 6 + length:
            return False
        body = bytes(buffer[1 : 4 + length])
        (check,) = struct.unpack_from(">H", buffer, 4 + length)
        del buffer[: 6 + length]
        if check != protocol.crc16(body):
            self._send(protocol.reply(NAK, opcode, bytes((Refusal.CHECKSUM,))))
        else:
            self._command(opcode, body[3:])
        return True

    def _take_text_line(self) -> bool:
        """Answers the text line at the start of the buffer; False while it
        has not ended."""
        buffer = self._buffer
        found = TEXT_END.search(buffer)
        if found is None:
            # Past the limit only the fact that the line is too long matters.
            del buffer[TEXT_LIMIT + 1 :]
            return False
        end = found.start()
        if buffer[end] == SOH:
            del buffer[:end]  # the line is abandoned: a packet begins
            return True
        line = bytes(buffer[:end])
        del buffer[: end + 1]
        self._send(self._text_reply(line).encode("ascii") + b"\r\n")
        return True

    def _send(self, data: bytes) -> None:
        if self.baudrate:
            time.sleep(len(data) * 10 / self.baudrate)
        self.send_raw(data)

    # Commands.

    def _command(self, opcode: int, payload: bytes) -> None:
        faults = self.faults
        fault = faults.command_fault()
        if fault == "power_cycle":
            with self.lock:
                self._power_on()
        elif fault == "disconnect":
            self._deaf_until = self.clock() + faults.outage
            self._buffer.clear()
        elif fault == "busy":
            # Busy for a while, so that this command is refused below.
            self.busy_until = self.clock() + min(faults.busy_time, 1.0)
        if fault in ("ignore_command", "power_cycle", "disconnect"):
            return  # the command is lost
        if opcode not in ALWAYS_ANSWERED and self.busy:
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
            flags = (protocol.STATUS_LOST if self.lost else 0) | (
                protocol.STATUS_BUSY if self.busy else 0
            )
            return struct.pack(">BBHH", flags, self.mask, self.x, self.y)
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

    def _text_reply(self, line: bytes) -> str:
        """The answer to a text line (without its end), always ASCII."""
        if len(line) > TEXT_LIMIT:
            return f"ERR a text line holds at most {TEXT_LIMIT} characters"
        if not PRINTABLE.fullmatch(line):
            return "ERR a text line holds only printable ASCII (bytes 20 to 7E)"
        words = line.decode("ascii").upper().split()
        if words[0] in ("ID", "STATUS", "RESET") and len(words) > 1:
            return f"ERR {words[0]} takes nothing after it"
        with self.lock:
            if words == ["ID"]:
                return protocol.IDENTITY
            if words == ["STATUS"]:
                state = "BUSY" if self.busy else "READY"
                return f"{state} LOST={int(self.lost)} MASK={self.mask:02X} X={self.x} Y={self.y}"
            if words[0] in ("RESET", "READ") and self.busy:
                return "ERR busy, try again"
            if words == ["RESET"]:
                self._power_on()
                self.lost = False
                return "OK"
            if words[0] == "READ":
                return self._text_read(words[1:])
        return f"ERR unknown command '{words[0]}': expected ID, STATUS, RESET or READ x y"

    def _text_read(self, numbers: list[str]) -> str:
        if len(numbers) != 2 or not all(number.isdigit() for number in numbers):
            return "ERR expected READ x y with whole numbers"
        x, y = (int(number) for number in numbers)
        if not (x < protocol.WIDTH and y < protocol.HEIGHT):
            return "ERR x and y must be 0 to 511"
        value = int(self.memory[y, x])
        red, green, blue = (int(v) for v in self.lut[value])
        return f"PIXEL {x} {y} {value} RGB {red} {green} {blue}"


class _Refused(Exception):
    def __init__(self, code: Refusal) -> None:
        super().__init__(code.name)
        self.code = code


class PtyServer(PtyLink):
    """The 8-bit frame buffer simulator behind a pseudo-terminal; ``port``
    is the path to open (e.g. ``/dev/pts/7``), ``device`` the simulator."""

    def __init__(self, faults: Faults | None = None, baudrate: int | None = None) -> None:
        super().__init__(lambda send: Fb8Simulator(send, faults, baudrate))
