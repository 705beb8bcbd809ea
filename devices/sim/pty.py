"""A simulated serial device behind a real pseudo-terminal: programs open
``port`` as they would ``/dev/ttyUSB0`` (pyserial, miniterm, any terminal),
and the device logic reads and answers on the other side.

Two threads serve it. One only reads the pseudo-terminal and stamps each
chunk with the moment it arrived, so that a device busy with a slow command
(a paced reply, a settle time) still sees when its input really came, which
is what its inter-byte timeout is about. The other hands the chunks to the
device in order. A device never raises for anything on its line; should one
do so all the same (a bug), the failure is logged and kept in ``failures``,
and the link goes on serving, as the device it stands for would.
"""

from __future__ import annotations

import errno
import logging
import os
import queue
import select
import threading
import time
from collections.abc import Callable
from typing import Any, Protocol, TypeVar

log = logging.getLogger("devices.sim")

# A reply that the host leaves unread this long is lost from where it stands,
# as it would be on a line without flow control.
WRITE_STALL = 1.0


_Link = TypeVar("_Link", bound="PtyLink")


class LineDevice(Protocol):
    def receive(self, data: bytes, arrived: float | None = None) -> None: ...


class PtyLink:
    """``make_device(send)`` builds the device; it gets each chunk that
    arrives through ``receive(data, arrived)`` (``arrived`` on the
    ``time.monotonic`` clock) and answers by calling ``send``."""

    def __init__(self, make_device: Callable[[Callable[[bytes], None]], Any]) -> None:
        import pty
        import tty

        self._master, self._slave = pty.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        try:
            self.device = make_device(self._send)
        except BaseException:
            os.close(self._master)
            os.close(self._slave)
            raise
        self.failures: list[str] = []
        self.dropped = 0  # reply bytes the host left unread until they were lost
        self._chunks: queue.Queue[tuple[float, bytes]] = queue.Queue()
        self._stop = threading.Event()
        self._threads = [
            threading.Thread(target=self._read, name="pty-line", daemon=True),
            threading.Thread(target=self._serve, name="pty-device", daemon=True),
        ]
        for thread in self._threads:
            thread.start()

    @property
    def alive(self) -> bool:
        """Whether both threads are still serving."""
        return all(thread.is_alive() for thread in self._threads)

    def _send(self, data: bytes) -> None:
        view = memoryview(data)
        stalled_since = time.monotonic()
        while view and not self._stop.is_set():
            try:
                written = os.write(self._master, view)
            except BlockingIOError:
                written = 0
            except OSError as error:
                if error.errno != errno.EIO:
                    raise
                written = 0  # nobody has the port open: the line is idle
            if written:
                view = view[written:]
                stalled_since = time.monotonic()
                continue
            if time.monotonic() - stalled_since > WRITE_STALL:
                self.dropped += len(view)
                return
            select.select([], [self._master], [], 0.05)

    def _read(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                data = os.read(self._master, 65536)
            except BlockingIOError:
                continue
            except OSError:
                # EIO: no process has the slave open just now; wait for one.
                time.sleep(0.05)
                continue
            if data:
                self._chunks.put((time.monotonic(), data))

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                arrived, data = self._chunks.get(timeout=0.05)
            except queue.Empty:
                continue
            try:
                self.device.receive(data, arrived)
            except Exception as error:  # a device bug must not end the service
                log.exception("simulated device on %s: internal error", self.port)
                self.failures.append(f"{type(error).__name__}: {error}")

    def close(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join()
        os.close(self._master)
        os.close(self._slave)

    def __enter__(self: _Link) -> _Link:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()
