"""A simulated serial device behind a real pseudo-terminal: programs open
``port`` as they would ``/dev/ttyUSB0`` (pyserial, miniterm, any terminal),
and the device logic reads and answers on the other side in a thread."""

from __future__ import annotations

import os
import select
import threading
from collections.abc import Callable
from typing import Any, Protocol


class LineDevice(Protocol):
    def receive(self, data: bytes) -> None: ...


class PtyLink:
    """``make_device(send)`` builds the device; it gets each chunk that
    arrives through ``receive`` and answers by calling ``send``."""

    def __init__(self, make_device: Callable[[Callable[[bytes], None]], Any]) -> None:
        import pty
        import tty

        self._master, self._slave = pty.openpty()
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self.device = make_device(self._send)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="pty-device", daemon=True)
        self._thread.start()

    def _send(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            written = os.write(self._master, view)
            view = view[written:]

    def _serve(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                data = os.read(self._master, 65536)
            except OSError:
                return
            self.device.receive(data)

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        os.close(self._master)
        os.close(self._slave)

    def __enter__(self) -> PtyLink:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()
