"""The connected equipment of a shoot: a frame buffer and the film
recorder photographing its video, real or simulated. The simulated rig
wires the simulated recorder's CRT to the simulated frame buffer's video
and keeps its film in the roll folder (``camera/``), so a shoot resumed in
another process finds the same film."""

from __future__ import annotations

import contextlib
import logging
import math
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from devices.connection import Timing, open_framebuffer
from devices.errors import DeviceError
from devices.film_recorder import Recorder
from devices.framebuffer import FrameBuffer
from devices.matrix3000 import Matrix3000
from devices.matrix3000.protocol import BACKS
from devices.sim.faults import Faults
from devices.sim.matrix3000 import CameraFaults, SimClock
from portray.errors import PortrayError
from recorder.sim.camera_back import SimulatedRecorder
from recorder.sim.roll import FilmStoreError

log = logging.getLogger("recorder.rig")
# The simulated frame buffers answer at once: short timeouts and pauses make
# a shoot through injected faults quick, and no reply waits for line time.
SIMULATED_TIMING = Timing(
    serial_timeout=0.2,
    usb_timeout=0.2,
    paced=False,
    fb8_resync_delay=0.06,
    comtal_resync_delay=0.05,
    reconnect_timeout=0.5,
)
SIMULATED_FB8_BAUD = 115200


class StoppableClock(SimClock):
    """Simulated time whose waits end at once when the rig is closed, so
    that Ctrl-C in the middle of a simulated exposure or advance is not
    held up until it ends. Only the wait is cut short: the simulated time
    and what reaches the film are the same."""

    def __init__(self, speed: float = math.inf) -> None:
        super().__init__(speed)
        self.stopped = threading.Event()

    def sleep(self, seconds: float) -> None:
        self.now += seconds
        if math.isfinite(self.speed) and seconds > 0:
            self.stopped.wait(seconds / self.speed)


class StoredCamera(SimulatedRecorder):
    """The simulated recorder of a roll folder. When its film cannot be
    kept there (a full disk, a file-size limit) it falls silent for good,
    as a recorder whose film transport failed would: answering on from
    film that is not on disk would make the roll folder disagree with the
    journal. ``failure`` says why, for the message that stops the shoot."""

    failure: FilmStoreError | None = None

    def receive(self, data: bytes, arrived: float | None = None) -> None:
        if self.failure is not None:
            return
        try:
            super().receive(data, arrived)
        except FilmStoreError as error:
            log.warning("the simulated recorder stops: %s", error)
            self.failure = error


@dataclass
class Rig:
    recorder: Recorder
    framebuffer: FrameBuffer
    camera: SimulatedRecorder | None = None
    framebuffer_device: Any = None
    closers: list[Any] = field(default_factory=list)
    clock: StoppableClock | None = None

    def close(self) -> None:
        """Closes everything, even after a device went away: a port that
        hung up cannot be closed cleanly, and nothing more can be done."""
        if self.clock is not None:
            self.clock.stopped.set()
        closers, self.closers = self.closers, []
        close_all(closers)

    def camera_failure(self) -> FilmStoreError | None:
        """Why the simulated recorder stopped answering, if it could not
        keep its film."""
        return getattr(self.camera, "failure", None)

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def close_all(closers: list[Any]) -> None:
    for closer in closers:
        with contextlib.suppress(DeviceError, OSError):
            closer.close()


def simulated_rig(
    roll: Path,
    framebuffer: str = "comtal",
    clock: StoppableClock | None = None,
    line_faults: Faults | None = None,
    camera_faults: CameraFaults | None = None,
    framebuffer_faults: Faults | None = None,
    camera_back: str = "still",
) -> Rig:
    """The simulated frame buffer and recorder, through the real transports
    (pseudo-terminals for the serial devices, a pyusb backend for USB);
    the recorder is fitted with the camera back ``camera_back``."""
    from devices.serial_transport import SerialTransport
    from devices.sim.pty import PtyLink

    clock = clock or StoppableClock()
    connection = open_framebuffer(
        framebuffer,
        simulated=True,
        baud=SIMULATED_FB8_BAUD,
        timing=SIMULATED_TIMING,
        faults=framebuffer_faults,
    )
    device = connection.device
    closers: list[Any] = [connection]
    try:
        # Nothing is left open when the camera cannot read its film.
        link = PtyLink(
            lambda send: StoredCamera(
                send,
                device,
                store=roll / "camera",
                clock=clock,
                faults=line_faults,
                camera_faults=camera_faults,
                back=BACKS[camera_back],
            )
        )
    except BaseException:
        close_all(closers)
        raise
    recorder_line = SerialTransport(link.port, baudrate=9600, timeout=0.3)
    closers = [recorder_line, link, *closers]
    recorder = Matrix3000(recorder_line, reply_timeout=0.3, action_time_scale=1.0 / clock.speed)
    return Rig(recorder, connection.driver, link.device, device, closers, clock)


def hardware_rig(
    port: str,
    framebuffer: str,
    framebuffer_port: str | None,
    framebuffer_usb: str | None,
    baud: int = 9600,
) -> Rig:
    """A real recorder on ``port`` and a real frame buffer."""
    from devices.serial_transport import SerialTransport

    if framebuffer == "fb8" and framebuffer_port is None:
        raise PortrayError(
            "a real 8-bit frame buffer needs its serial port: add --framebuffer-port"
        )
    closers: list[Any] = []
    try:
        recorder_line = SerialTransport(port, baudrate=baud, timeout=2.0)
        closers.append(recorder_line)
        connection = open_framebuffer(framebuffer, port=framebuffer_port, usb=framebuffer_usb)
        closers.append(connection)
    except BaseException:
        close_all(closers)
        raise
    return Rig(Matrix3000(recorder_line), connection.driver, closers=closers)
