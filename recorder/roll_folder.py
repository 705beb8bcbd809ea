"""Shooting pictures into a roll folder: what every shoot job shares,
whatever made its pictures (``portray shoot``'s scenes, ``portray
calibrate --shoot-targets``' target sheets).

A roll folder holds one shoot: its journal (``recorder.journal``), its
log, the simulated recorder's film and, after a simulated shoot, the
developed slides (docs/shoot.md). The rig is opened, the pictures shot
(``recorder.exposure.Shoot``) and the rig closed; every way a shoot stops
becomes one message with one next step.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from portray.errors import PortrayError

if TYPE_CHECKING:
    import numpy as np

    from recorder.exposure import PictureSource, ShootResult
    from recorder.films import FilmType
    from recorder.journal import Journal
    from recorder.rig import Rig

T = TypeVar("T")


class ShootInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a shoot that had begun; the message says how to
    finish it. A ``KeyboardInterrupt``, so that it stops whatever called
    the shoot as Ctrl-C does."""


@dataclass(frozen=True)
class RigChoice:
    """The rig a shoot runs on, as named. Without ``port``, the simulated
    frame buffer and recorder, their clock ``sim_speed`` times real time;
    with it, the real recorder on that serial port and a real frame
    buffer: an 8-bit one (``fb8``) on ``framebuffer_port``, or a Comtal
    found by its USB ids (``framebuffer_usb``, ``VID:PID``; by default
    the Comtal's own). ``camera_back`` is the back the recorder has
    fitted (``still``, ``16mm``, ``35mm``; the simulated one is fitted
    with it).

    Examples
    --------
    >>> RigChoice(framebuffer="fb8", port="/dev/ttyUSB0").check()  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    devices.errors.PortrayError: a real 8-bit frame buffer needs its serial port: ...
    >>> RigChoice(sim_speed=1e9).check()
    """

    framebuffer: str = "comtal"
    port: str | None = None
    framebuffer_port: str | None = None
    framebuffer_usb: str | None = None
    sim_speed: float = 1.0
    camera_back: str = "still"

    def check(self) -> None:
        """Refuses, before any work, devices that do not go together."""
        from devices.errors import DeviceError
        from devices.framebuffer import FRAMEBUFFERS
        from devices.usb_transport import parse_usb_id

        if not (self.sim_speed > 0):
            raise PortrayError("--sim-speed must be positive")
        if self.framebuffer not in FRAMEBUFFERS:
            raise PortrayError(
                f"frame buffer {self.framebuffer!r}: expected one of {', '.join(FRAMEBUFFERS)}"
            )
        port, usb = self.framebuffer_port, self.framebuffer_usb
        if not self.port:
            if port or usb:
                raise PortrayError(
                    "--framebuffer-port and --framebuffer-usb go with a real recorder's --port"
                )
            return
        if self.framebuffer == "fb8":
            if not port:
                raise PortrayError(
                    "a real 8-bit frame buffer needs its serial port: add --framebuffer-port"
                )
            if usb:
                raise PortrayError("--framebuffer-usb names a Comtal, not the 8-bit frame buffer")
        elif port:
            raise PortrayError(
                "--framebuffer-port is the 8-bit frame buffer's serial port: add --framebuffer "
                "fb8 (a Comtal is found by its USB ids, --framebuffer-usb)"
            )
        elif usb:
            try:
                parse_usb_id(usb)
            except DeviceError as error:
                # The driver's message, said of the option that gave the ids.
                raise PortrayError(f"--framebuffer-usb {error}") from None

    def connect(self, roll: Path) -> Rig:
        """The devices, opened; the simulated recorder keeps its film in
        ``roll``."""
        from recorder.rig import StoppableClock, hardware_rig, simulated_rig

        self.check()
        if self.port:
            return hardware_rig(
                self.port, self.framebuffer, self.framebuffer_port, self.framebuffer_usb
            )
        return simulated_rig(
            roll,
            self.framebuffer,
            clock=StoppableClock(self.sim_speed),
            camera_back=self.camera_back,
        )


def open_roll(
    roll: str | os.PathLike[str],
    resume: bool,
    *,
    job: str | None = None,
    what: str = "shoot",
    other: str = "another --roll",
) -> Journal:
    """The journal of the roll folder ``roll``, checked before any work:
    a new shoot needs a folder that holds none, ``resume`` one that holds
    a shoot (whose header's ``"job"`` is ``job``, when given). The
    refusals name the shoot as ``what`` and the way out as ``other``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     open_roll(folder, resume=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    devices.errors.PortrayError: ...: there is no shoot here to resume
    """
    from portray.atomic import check_folder
    from recorder.journal import Journal

    # As given: a name that cannot be a folder is refused as typed.
    check_folder(roll)
    folder = Path(roll)
    journal = Journal.open(folder)
    header = journal.header()
    if header is not None and not resume:
        raise PortrayError(
            f"{folder}: this roll folder already holds a shoot: add --resume to finish it, or "
            f"give {other}"
        )
    if resume and (header is None or (job is not None and header.get("job") != job)):
        raise PortrayError(f"{folder}: there is no {what} here to resume")
    return journal


def make_roll_folder(roll: Path) -> None:
    """Makes the roll folder (and the folders above it) if need be."""
    try:
        roll.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise PortrayError(f"{roll}: cannot make the roll folder: {error.strerror}") from None


def shoot_pictures(
    roll: Path,
    journal: Journal,
    codes: np.ndarray | PictureSource,
    pictures: int,
    film: FilmType,
    rig: RigChoice,
    *,
    description: dict[str, Any],
    missing: Callable[[list[int]], str],
    on_exposure: Callable[[int, int], None] | None = None,
    magazine: int | None = None,
) -> ShootResult:
    """Shoots ``pictures`` frames of ``codes`` (the recorder's code values,
    as :class:`recorder.exposure.Shoot` takes them) on ``film`` with the
    rig ``rig`` names, into the roll folder ``roll`` whose ``journal``
    :func:`open_roll` gave, and on the simulator develops the film there
    (slides, or a motion-picture film's frames). On an animation back,
    film is loaded as a magazine of ``magazine`` feet.

    ``description`` goes into the journal's first line (what is shot,
    for a resume to check); ``missing(pictures)`` names the pictures a new
    roll must take when this one runs out; ``on_exposure(done, total)``
    follows the exposures, three a frame. The log of every device command
    is ``shoot.log`` in the folder, for the time of the shoot.
    """
    from devices.matrix3000.protocol import camera_back
    from recorder.exposure import Shoot

    back = camera_back(rig.camera_back)
    make_roll_folder(roll)
    total = 3 * pictures
    exposed = [0]
    if on_exposure is not None:
        on_exposure(0, total)

    def count() -> None:
        exposed[0] += 1
        if on_exposure is not None:
            on_exposure(exposed[0], total)

    def job(connected: Rig) -> ShootResult:
        outcome = Shoot(
            connected.recorder,
            connected.framebuffer,
            journal,
            codes,
            pictures,
            film,
            on_exposure=count,
            description=description,
            back=back,
            magazine=magazine,
        ).run()
        camera = connected.camera
        if camera is not None and camera.roll is not None:
            _develop(roll, camera.roll, back.animation)
        return outcome

    with _logging_to(roll / "shoot.log"):
        return shoot_on_rig(rig, roll, journal, job, missing)


def _develop(folder: Path, film: Any, motion_picture: bool) -> list[Path]:
    """The simulated film developed into the roll folder: slides, or a
    motion-picture film printed and projected (a video and a film strip)."""
    from recorder.sim.roll import write_roll_files

    if motion_picture:
        from recorder.sim.cine import write_cine_roll_files

        return write_cine_roll_files(folder, film)
    return write_roll_files(folder, film)


def shoot_on_rig(
    rig: RigChoice,
    roll: Path,
    journal: Journal,
    job: Callable[[Rig], T],
    missing: Callable[[list[int]], str],
) -> T:
    """Runs ``job`` on the rig ``rig`` names. Every way a shoot stops
    becomes one message with one next step: fix the device and resume,
    or, when the roll cannot hold the rest, shoot ``missing(pictures)``
    on a new roll."""
    from devices.errors import DeviceError
    from recorder.exposure import OutOfFilm

    try:
        connected = rig.connect(roll)
    except DeviceError as error:
        raise PortrayError(
            f"{error}: check the port and USB options and that the devices are connected and "
            "switched on"
        ) from None
    try:
        with connected:
            return job(connected)
    except OutOfFilm as error:
        film = "magazine" if rig.camera_back != "still" else "roll of film"
        raise PortrayError(
            f"{error}: load a new {film} and shoot {missing(error.missing)} into a new roll folder"
        ) from None
    except DeviceError as error:
        # A simulated recorder that could not keep its film fell silent: the
        # driver only saw the silence.
        cause = connected.camera_failure() or error
        if journal.header() is None:
            raise PortrayError(f"{cause}; nothing was shot: put that right and run again") from None
        raise PortrayError(
            f"{cause}; put that right and run the same command again with --resume (the "
            f"journal {journal.path} keeps what was done)"
        ) from None
    except KeyboardInterrupt:
        if journal.header() is not None:
            raise ShootInterrupted(
                "the shoot stopped; run the same command with --resume to finish it (the "
                f"journal {journal.path} keeps what was done)"
            ) from None
        raise


@contextlib.contextmanager
def _logging_to(path: Path) -> Iterator[None]:
    """Every device command and reply, logged to ``path`` while the block
    runs (the loggers of ``devices`` and ``recorder``)."""
    import logging

    class QuietFileHandler(logging.FileHandler):
        """The log is a record for people; the journal is the shoot's own.
        A log that cannot be written (a full disk) is not a reason to stop,
        nor to print a traceback for each line."""

        def handleError(self, record: logging.LogRecord) -> None:
            pass

    handler = QuietFileHandler(path, encoding="utf-8", delay=True)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    loggers = [logging.getLogger(name) for name in ("devices", "recorder")]
    for logger in loggers:
        logger.setLevel(logging.INFO)
        logger.addHandler(handler)
    try:
        yield
    finally:
        for logger in loggers:
            logger.removeHandler(handler)
        # Closing flushes: a full disk again, which is not the shoot's failure.
        with contextlib.suppress(OSError):
            handler.close()
