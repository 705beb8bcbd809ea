"""The 8-bit CLUT frame buffer driver (docs/protocols/fb8.md). It talks
only through a :class:`~devices.transport.Transport`.

Every command is idempotent, so a command whose reply is lost, garbled or
refused as busy is simply sent again. A load begins by checking that the
device is an 8-bit frame buffer of this protocol (IDENT). A load is finished only when the
device's own checksum of the memory and its lookup table read back match
what was sent and it reports no power loss since the load began; otherwise
the load starts again, and after a few tries fails with a message that
says what the device now holds.
"""

from __future__ import annotations

import logging
import struct
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from devices.errors import DeviceError, ProtocolError, TransportTimeout
from devices.exchange import Resend, exchange_with_retries, send_in_halves
from devices.fb8 import protocol
from devices.fb8.protocol import ACK, Opcode, Refusal, Status
from devices.framebuffer import FrameBufferDriver, checked_bytes, grey_lut
from devices.packbits import encode_rows

log = logging.getLogger("devices.fb8")
RESYNC_DELAY = 0.12  # seconds before a command is sent again after a line problem
SMALLEST_BLOCK = 64  # pixels: a block that fails whole is halved down to this


class NotAnFb8(DeviceError):
    """The device on the line is not an 8-bit frame buffer."""


@dataclass(eq=False)
class Fb8Driver(FrameBufferDriver):
    """An 8-bit frame buffer with a 256-entry lookup table.

    Parameters
    ----------
    transport
        The serial line (or anything else that carries the byte stream).
    retries
        How many times one command is re-sent before giving up.
    restarts
        How many times a load whose verification failed starts again.
    seconds_per_byte
        Transfer time of one byte on the line (10 / baud for 8N1), added to
        the reply timeout in proportion to the bytes a command moves.
    """

    driver_name = "fb8"
    width = protocol.WIDTH
    height = protocol.HEIGHT

    seconds_per_byte: float = 0.0
    resync_delay: float = RESYNC_DELAY
    busy_wait: float = 0.05
    busy_limit: float = 2.0

    # The exchange of one packet and its reply, with retries.

    def exchange(
        self,
        opcode: Opcode,
        payload: bytes = b"",
        reply_size: int = 0,
        retries: int | None = None,
    ) -> bytes:
        """Sends one command and returns the payload of its ACK. A damaged,
        missing or foreign reply, or NAK 01, is a line problem: the command
        goes again after ``resync_delay``, up to ``retries`` times (the
        driver's own unless given). NAK 05
        is the device saying it is busy: the command goes again every
        ``busy_wait`` seconds for up to ``busy_limit`` seconds."""
        data = protocol.packet(opcode, payload)
        timeout = self.transport.timeout + (len(data) + reply_size + 6) * self.seconds_per_byte
        busy_since: float | None = None

        def send() -> bytes:
            nonlocal busy_since
            while True:
                outcome = self._try(opcode, data, timeout)
                if outcome.status == ACK:
                    return outcome.payload
                # A NAK that is not a line problem: busy, which is no try of the line.
                now = time.monotonic()
                busy_since = now if busy_since is None else busy_since
                if now - busy_since >= self.busy_limit:
                    raise DeviceError(
                        f"fb8 {self.transport.name}: the device stayed busy (NAK 05 to "
                        f"{opcode.name}) for {self.busy_limit:g} s; try again later"
                    )
                self.resent += 1
                time.sleep(self.busy_wait)

        who = f"fb8 {self.transport.name}"
        tries = self.retries if retries is None else retries
        return exchange_with_retries(send, who, opcode.name, tries, self._resynchronise, log)

    def _try(self, opcode: Opcode, data: bytes, timeout: float) -> protocol.Reply:
        """One sending: the reply (an ACK or NAK 05), or :class:`Resend`
        saying what was wrong with it. Other refusals raise."""
        try:
            self.transport.write(data)
            header = self.transport.read_exact(4, timeout)
            length = struct.unpack(">H", header[2:4])[0]
            if length > protocol.LARGEST_PAYLOAD:
                raise ProtocolError(f"a reply length of {length} bytes")
            rest = self.transport.read_exact(length + 2, timeout)
            answer = protocol.parse_reply(header, rest)
        except TransportTimeout:
            raise Resend("no complete reply") from None
        if answer.opcode != opcode:
            raise Resend(f"a reply to opcode 0x{answer.opcode:02x}")
        if answer.status == ACK:
            return answer
        if len(answer.payload) != 1:
            raise Resend(f"a NAK with {len(answer.payload)} bytes of reason, not 1")
        code = answer.payload[0]
        if code == Refusal.CHECKSUM:
            raise Resend("the device saw a bad checksum")
        if code == Refusal.BUSY:
            return answer
        name = Refusal(code).name if code in {r.value for r in Refusal} else f"reason {code}"
        raise DeviceError(
            f"fb8 {self.transport.name}: {opcode.name} refused ({name}): a driver bug or "
            "a device of another kind"
        )

    def _resynchronise(self) -> None:
        """Waits out the device's inter-byte timeout, so that it has dropped
        any partial packet, and drops whatever reply is still coming."""
        self.resent += 1
        time.sleep(self.resync_delay)
        self.transport.discard_input()

    # Single commands.

    def identify(self) -> str:
        return self.exchange(Opcode.IDENT, reply_size=64).decode("ascii", "replace")

    def check_identity(self) -> None:
        """Refuses a device that is not an 8-bit frame buffer of this
        protocol's version: IDENT must answer exactly its identity."""
        problem = self.identity_problem(self.identify(), protocol.IDENTITY, "an 8-bit frame buffer")
        if problem is not None:
            raise NotAnFb8(f"{problem}. Check the port")

    def wait_while_busy(self) -> Status:
        """The status once the device is not busy (polled every
        ``busy_wait`` seconds for up to ``busy_limit``)."""
        deadline = time.monotonic() + self.busy_limit
        status = self.status()
        while status.busy:
            if time.monotonic() >= deadline:
                raise DeviceError(
                    f"fb8 {self.transport.name}: the device stayed busy for "
                    f"{self.busy_limit:g} s; try again later"
                )
            time.sleep(self.busy_wait)
            status = self.status()
        return status

    def status(self) -> Status:
        return self.parsed(protocol.parse_status, self.exchange(Opcode.STATUS, reply_size=6))

    def reset(self) -> None:
        self.exchange(Opcode.RESET)

    def clear(self, value: int = 0) -> None:
        self.exchange(Opcode.FLOOD, bytes((value,)))

    def set_mask(self, mask: int) -> None:
        self.exchange(Opcode.WRMASK, bytes((mask,)))

    def move(self, x: int, y: int) -> None:
        self.exchange(Opcode.MOVABS, struct.pack(">HH", x, y))

    def set_lut_entry(self, index: int, color: tuple[int, int, int]) -> None:
        self.exchange(Opcode.LUT8, bytes((index, *color)))

    def lut_ramp(
        self, first: int, last: int, low: tuple[int, int, int], high: tuple[int, int, int]
    ) -> None:
        self.exchange(Opcode.LUTRMP, bytes((first, last, *low, *high)))

    def write_lut(self, table: np.ndarray) -> None:
        """All 256 entries in one LUTBLK."""
        data = np.asarray(table, dtype=np.uint8).reshape(256, 3).tobytes()
        self.exchange(Opcode.LUTBLK, bytes((0,)) + data)

    def read_lut(self) -> np.ndarray:
        data = self.exchange(Opcode.READLUT, reply_size=768)
        if len(data) != 768:
            raise ProtocolError(
                f"fb8 {self.transport.name}: READLUT gave {len(data)} bytes, not 768"
            )
        table: np.ndarray = np.frombuffer(data, dtype=np.uint8).reshape(256, 3).copy()
        return table

    def checksum(self, x: int, y: int, rows: int, columns: int) -> int:
        data = self.exchange(Opcode.CHECKSUM, protocol.region(x, y, rows, columns), reply_size=4)
        if len(data) != 4:
            raise ProtocolError(f"fb8 {self.transport.name}: CHECKSUM gave {len(data)} bytes")
        value: int = struct.unpack(">I", data)[0]
        return value

    def read_back(self, x: int = 0, y: int = 0, rows: int = 512, columns: int = 512) -> np.ndarray:
        """The memory of a rectangle, read in blocks of at most 4096 pixels
        (halved where the line damages a whole block's reply every time)."""
        _check_region(x, y, rows, columns)
        out = np.empty((rows, columns), dtype=np.uint8)

        def read(top: int, left: int, count: int, width: int, tries: int) -> None:
            region = protocol.region(x + left, y + top, count, width)
            data = self.exchange(Opcode.READ, region, count * width, tries - 1)
            if len(data) != count * width:
                raise ProtocolError(f"fb8 {self.transport.name}: READ gave {len(data)} bytes")
            block = np.frombuffer(data, dtype=np.uint8).reshape(count, width)
            out[top : top + count, left : left + width] = block

        for top, count in self._blocks(rows, columns):
            self._in_halves(top, count, columns, None, read, "READ")
        return out

    def write_rectangle(self, plane: np.ndarray, x: int = 0, y: int = 0) -> None:
        """Writes a plane at (x, y) in blocks of whole rows, each as RUNS or
        PIXELS, whichever is shorter (halved where the line damages a whole
        block every time)."""
        plane = np.ascontiguousarray(plane, dtype=np.uint8)
        rows, columns = plane.shape
        _check_region(x, y, rows, columns)

        def move(top: int, left: int, count: int, width: int) -> None:
            self.move(x + left, y + top)

        def write(top: int, left: int, count: int, width: int, tries: int) -> None:
            block = np.ascontiguousarray(plane[top : top + count, left : left + width])
            raw = block.tobytes()
            coded = encode_rows(raw, width)
            size = struct.pack(">HH", count, width)
            if len(coded) < len(raw):
                self.exchange(Opcode.RUNS, size + coded, retries=tries - 1)
            else:
                self.exchange(Opcode.PIXELS, size + raw, retries=tries - 1)

        for top, count in self._blocks(rows, columns):
            self._in_halves(top, count, columns, move, write, "PIXELS")

    @staticmethod
    def _blocks(rows: int, columns: int) -> list[tuple[int, int]]:
        """(first row, rows) of each block of whole rows of at most 4096 pixels."""
        step = max(1, protocol.BLOCK_PIXELS // columns)
        return [(top, min(step, rows - top)) for top in range(0, rows, step)]

    def _in_halves(
        self,
        first: int,
        rows: int,
        columns: int,
        position: Callable[[int, int, int, int], None] | None,
        transfer: Callable[[int, int, int, int, int], None],
        what: str,
    ) -> None:
        """One block of rows from ``first`` on, through :func:`send_in_halves`."""

        def at(top: int, left: int, count: int, width: int) -> None:
            if position is not None:
                position(first + top, left, count, width)

        def moved(top: int, left: int, count: int, width: int, tries: int) -> None:
            transfer(first + top, left, count, width, tries)

        who = f"fb8 {self.transport.name}"
        send_in_halves(rows, columns, at, moved, SMALLEST_BLOCK, self.retries, who, what, log)

    # Whole pictures, verified.

    def load_indexed(self, indices: np.ndarray, table: np.ndarray, x: int = 0, y: int = 0) -> None:
        """Loads an 8-bit picture and its lookup table, and verifies both."""
        plane = checked_bytes(indices)
        lut = checked_bytes(table, (256, 3))
        rows, columns = plane.shape
        _check_region(x, y, rows, columns)
        expected = zlib.crc32(plane.tobytes())
        self.check_identity()
        self.load_verified(
            lambda: self._load_once(plane, lut, x, y, expected),
            log,
        )
        log.info(
            "fb8 %s: loaded and verified a %dx%d picture at (%d, %d)",
            self.transport.name,
            columns,
            rows,
            x,
            y,
        )

    def _load_once(
        self, plane: np.ndarray, lut: np.ndarray, x: int, y: int, expected: int
    ) -> str | None:
        """One load and its verification: what was wrong, or ``None``."""
        rows, columns = plane.shape
        if self.wait_while_busy().lost:
            self.reset()
        self.set_mask(0xFF)
        self.write_lut(lut)
        self.write_rectangle(plane, x, y)
        if self.status().lost:
            return self.lost_in_load
        if self.checksum(x, y, rows, columns) != expected:
            return "the memory's checksum does not match the picture sent"
        if not np.array_equal(self.read_lut(), lut):
            return "the lookup table read back differs"
        if self.status().lost:
            return self.lost_in_verification
        return None

    def show_grey(self, plane: np.ndarray, lut: np.ndarray | None = None) -> None:
        self.load_indexed(plane, grey_lut(lut))


def _check_region(x: int, y: int, rows: int, columns: int) -> None:
    if not (
        x >= 0 and y >= 0 and rows >= 1 and columns >= 1 and x + columns <= 512 and y + rows <= 512
    ):
        raise ValueError(f"a {columns}x{rows} rectangle at ({x}, {y}) does not fit in 512x512")
