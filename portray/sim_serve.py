"""``portray sim serve``: simulated devices on pseudo-terminals, for other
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

import argparse
import signal
import sys
import threading
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from portray.errors import PortrayError

HINTS = {
    "fb8": "python -m serial.tools.miniterm {port} {baud}   (type ID and Enter)",
    "comtal": "a program that writes the messages of docs/protocols/comtal.md to {port}",
    "matrix3000": "python -m serial.tools.miniterm {port} 9600   (type V and Enter)",
}


def run(arguments: argparse.Namespace) -> int:
    """Serves ``arguments.device`` until SIGTERM or Ctrl-C."""
    faults = _faults(arguments.faults)
    _check_options(arguments)
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        with ExitStack() as stack:
            served, video = _start(arguments, faults, stack)
            for name, link in served:
                print(f"{name} simulator on {link.port}", flush=True)
            for name, link in served:
                hint = HINTS[name].format(port=link.port, baud=arguments.baud or 38400)
                print(f"{name}: open it with: {hint}", file=sys.stderr)
            print("Ctrl-C here stops it", file=sys.stderr, flush=True)
            _wait(stop)
    finally:
        signal.signal(signal.SIGTERM, previous)
    if arguments.video and video is not None:
        from portray.imageio import write_image

        write_image(Path(arguments.video), video.video())
        print(f"wrote {arguments.video}", file=sys.stderr)
    return 0


def _faults(spec: str) -> Any:
    from devices.sim.faults import Faults

    try:
        return Faults.parse(spec)
    except ValueError as error:
        raise PortrayError(f"--faults: {error}") from None


def _check_options(arguments: argparse.Namespace) -> None:
    recorder = arguments.device == "matrix3000"
    if not recorder and (arguments.framebuffer or arguments.roll):
        raise PortrayError("--framebuffer and --roll go with matrix3000")
    if not recorder and arguments.speed != 1.0:
        raise PortrayError("--speed goes with matrix3000 (the frame buffers keep real time)")
    if not (arguments.speed > 0):
        raise PortrayError("--speed must be a positive number")
    if arguments.baud and arguments.device != "fb8" and arguments.framebuffer != "fb8":
        raise PortrayError("--baud paces the 8-bit frame buffer: serve fb8 to use it")
    if arguments.video and recorder and not arguments.framebuffer:
        raise PortrayError("--video saves a frame buffer's picture: add --framebuffer")


def _start(
    arguments: argparse.Namespace, faults: Any, stack: ExitStack
) -> tuple[list[tuple[str, Any]], Any]:
    """The served devices (name, link), in the order printed, and the
    device whose video ``--video`` saves."""
    from devices.sim.faults import Faults

    served: list[tuple[str, Any]] = []
    framebuffer = arguments.framebuffer if arguments.device == "matrix3000" else arguments.device
    video = None
    if framebuffer == "fb8":
        from devices.sim.fb8 import PtyServer

        link: Any = stack.enter_context(PtyServer(faults=faults, baudrate=arguments.baud))
        served.append(("fb8", link))
        video = link.device
    elif framebuffer == "comtal":
        from devices.sim.comtal import ComtalPtyServer

        link = stack.enter_context(ComtalPtyServer(faults=faults))
        served.append(("comtal", link))
        video = link.device.device
    if arguments.device == "matrix3000":
        # Each device draws its faults from its own generator.
        recorder_faults = Faults.parse(arguments.faults) if framebuffer else faults
        recorder = stack.enter_context(_recorder(arguments, recorder_faults, video))
        served.append(("matrix3000", recorder))
    return served, video


def _recorder(arguments: argparse.Namespace, faults: Any, video: Any) -> Any:
    from devices.sim.matrix3000 import SimClock
    from devices.sim.pty import PtyLink
    from recorder.sim.camera_back import SimulatedRecorder

    store = Path(arguments.roll) if arguments.roll else None
    clock = SimClock(arguments.speed)
    # A damaged film store raises its own one-line error here.
    return PtyLink(
        lambda send: SimulatedRecorder(send, video, store=store, clock=clock, faults=faults)
    )


def _wait(stop: threading.Event) -> None:
    try:
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
