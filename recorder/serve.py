"""Simulated devices on pseudo-terminals, for other
programs to open as they would a serial port, until stopped.

Each device served prints one line on standard output, ``NAME simulator on
PORT``, frame buffer first; how to talk to it goes to standard error. The
8-bit frame buffer and the Matrix 3000 are serial devices; the Comtal's USB
bulk channel is carried on its pseudo-terminal as a byte stream
(docs/protocols/comtal.md, "Served on a pseudo-terminal"). A served
Matrix 3000 photographs the video of a frame buffer served beside it
(``--framebuffer``), or has no video signal.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from portray.errors import PortrayError

HINTS = {
    "fb8": "python -m serial.tools.miniterm {port} {baud}   (type ID and Enter)",
    "comtal": "a program that writes the messages of docs/protocols/comtal.md to {port}",
    "matrix3000": "python -m serial.tools.miniterm {port} 9600   (type V and Enter)",
}


def serve(
    device: str,
    *,
    framebuffer: str | None = None,
    roll: str | os.PathLike[str] | None = None,
    speed: float = 1.0,
    baud: int | None = None,
    faults: str = "",
    video: str | os.PathLike[str] | None = None,
    camera_back: str = "still",
    on_ready: Callable[[list[tuple[str, str, str]]], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serves the simulated ``device`` ("fb8", "comtal" or "matrix3000")
    until ``stop`` is set, SIGTERM arrives or Ctrl-C.

    Parameters
    ----------
    device
        What to serve; a Matrix 3000 photographs the video of the frame
        buffer ``framebuffer`` served beside it (or has no video signal).
    roll
        Matrix 3000: the folder that keeps its film (default: in memory).
    speed
        Matrix 3000: its clock, times real time.
    baud
        fb8: pace input and replies at this line rate (default: at once).
    faults
        Fault injection, e.g. ``"drop_byte=1e-4,busy=0.01,seed=1"``.
    video
        Where to save the frame buffer's picture when stopped.
    camera_back
        Matrix 3000: the camera back fitted (``still``, ``16mm``, ``35mm``).
    on_ready
        Called once every device is served, with ``(name, port, hint)`` for
        each, frame buffer first: the hint says how to open it.

    Examples
    --------
    >>> import threading
    >>> stop = threading.Event()
    >>> def ready(served):
    ...     print([name for name, port, hint in served])
    ...     stop.set()
    >>> serve("fb8", on_ready=ready, stop=stop)
    ['fb8']
    """
    options = _Options(device, framebuffer, roll, speed, baud, video, camera_back)
    injected = _faults(faults)
    _check_options(options)
    stop = stop or threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        with ExitStack() as stack:
            served, shown = _start(options, faults, injected, stack)
            if on_ready is not None:
                on_ready(
                    [
                        (name, link.port, HINTS[name].format(port=link.port, baud=baud or 38400))
                        for name, link in served
                    ]
                )
            _wait(stop)
    finally:
        signal.signal(signal.SIGTERM, previous)
    if video and shown is not None:
        from portray.imageio import write_image

        write_image(Path(video), shown.video())


@dataclass(frozen=True)
class _Options:
    device: str
    framebuffer: str | None
    roll: str | os.PathLike[str] | None
    speed: float
    baud: int | None
    video: str | os.PathLike[str] | None
    camera_back: str = "still"


def _faults(spec: str) -> Any:
    from devices.sim.faults import Faults

    try:
        return Faults.parse(spec)
    except ValueError as error:
        raise PortrayError(f"--faults: {error}") from None


def _check_options(options: _Options) -> None:
    recorder = options.device == "matrix3000"
    if not recorder and (options.framebuffer or options.roll):
        raise PortrayError("--framebuffer and --roll go with matrix3000")
    if not recorder and options.speed != 1.0:
        raise PortrayError("--speed goes with matrix3000 (the frame buffers keep real time)")
    if not (options.speed > 0):
        raise PortrayError("--speed must be a positive number")
    if options.baud and options.device != "fb8" and options.framebuffer != "fb8":
        raise PortrayError("--baud paces the 8-bit frame buffer: serve fb8 to use it")
    if options.video and recorder and not options.framebuffer:
        raise PortrayError("--video saves a frame buffer's picture: add --framebuffer")
    if not recorder and options.camera_back != "still":
        raise PortrayError("--camera-back goes with matrix3000")
    from devices.matrix3000.protocol import BACKS

    if options.camera_back not in BACKS:
        raise PortrayError(
            f"--camera-back {options.camera_back}: expected one of {', '.join(BACKS)}"
        )


def _start(
    options: _Options, spec: str, faults: Any, stack: ExitStack
) -> tuple[list[tuple[str, Any]], Any]:
    """The served devices (name, link), in the order printed, and the
    device whose video ``--video`` saves."""
    from devices.sim.faults import Faults

    served: list[tuple[str, Any]] = []
    framebuffer = options.framebuffer if options.device == "matrix3000" else options.device
    video = None
    if framebuffer == "fb8":
        from devices.sim.fb8 import PtyServer

        link: Any = stack.enter_context(PtyServer(faults=faults, baudrate=options.baud))
        served.append(("fb8", link))
        video = link.device
    elif framebuffer == "comtal":
        from devices.sim.comtal import ComtalPtyServer

        link = stack.enter_context(ComtalPtyServer(faults=faults))
        served.append(("comtal", link))
        video = link.device.device
    if options.device == "matrix3000":
        # Each device draws its faults from its own generator.
        recorder_faults = Faults.parse(spec) if framebuffer else faults
        recorder = stack.enter_context(_recorder(options, recorder_faults, video))
        served.append(("matrix3000", recorder))
    return served, video


def _recorder(options: _Options, faults: Any, video: Any) -> Any:
    from devices.matrix3000.protocol import BACKS
    from devices.sim.matrix3000 import SimClock
    from devices.sim.pty import PtyLink
    from recorder.sim.camera_back import SimulatedRecorder

    store = Path(options.roll) if options.roll else None
    clock = SimClock(options.speed)
    back = BACKS[options.camera_back]
    # A damaged film store, or one of another back, raises its own one-line error here.
    return PtyLink(
        lambda send: SimulatedRecorder(
            send, video, store=store, clock=clock, faults=faults, back=back
        )
    )


def _wait(stop: threading.Event) -> None:
    try:
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
