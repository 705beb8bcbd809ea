"""``portray shoot``: render a scene and photograph it onto film with a
film recorder, one slide per frame (see ``recorder.shoot``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from portray.errors import PortrayError

T = TypeVar("T")


def add_commands(commands: Any, positive_int: Any) -> None:
    shoot = commands.add_parser(
        "shoot",
        help="render a scene and expose it onto film with a film recorder (real or simulated)",
        description=(
            "Render a scene, map it to the recorder's channel space (--profile, default the "
            "film-recorder profile), and for each frame show the red, green and blue channels "
            "as grey on the frame buffer and expose each through the matching filter, then "
            "advance. A journal in the roll folder records every step, so that a shoot cut "
            "short is finished with --resume without exposing anything twice. Without "
            "--port the simulated frame buffer and recorder are used and the developed slides "
            "are written to the roll folder."
        ),
    )
    shoot.add_argument(
        "scenes",
        nargs="+",
        metavar="SCENE",
        help="scene descriptions (.scn) or compiled scenes (.csd): each is one picture of the "
        "roll, shot on --frames frames",
    )
    shoot.add_argument("--recorder", choices=("matrix3000",), default="matrix3000")
    shoot.add_argument("--framebuffer", choices=("comtal", "fb8"), default="comtal")
    shoot.add_argument("--port", metavar="URL", help="the recorder's serial port (real hardware)")
    shoot.add_argument("--framebuffer-port", metavar="URL", help="a real 8-bit frame buffer's port")
    shoot.add_argument("--framebuffer-usb", metavar="VID:PID", help="a real Comtal's USB ids")
    shoot.add_argument("--profile", metavar="FILE", help="the recorder's display profile")
    shoot.add_argument(
        "--frames", type=positive_int, default=1, help="slides of each scene (default 1)"
    )
    shoot.add_argument("--roll", metavar="DIR", help="the roll folder (default SCENE-roll)")
    shoot.add_argument("--resume", action="store_true", help="finish a shoot cut short")
    shoot.add_argument(
        "--sim-speed",
        type=float,
        default=1.0,
        metavar="X",
        help="run the simulated recorder's clock X times real time (default 1)",
    )
    shoot.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="render on a Dask cluster: tcp://HOST:8786, or local[:N] for N worker processes "
        "here (every render finishes before the first exposure)",
    )
    shoot.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    shoot.set_defaults(handler=run_shoot)


def run_shoot(arguments: argparse.Namespace) -> int:
    import numpy as np

    from portray.atomic import check_folder, write_text_atomically
    from portray.display import load_profile, xyz_to_device_codes
    from portray.progress import ProgressBar
    from recorder.films import DEFAULT_FILM, film_type
    from recorder.journal import Journal
    from recorder.rig import Rig
    from recorder.shoot import Shoot, ShootResult, roll_summary, write_roll_files

    scenes = [Path(name) for name in arguments.scenes]
    roll = Path(arguments.roll) if arguments.roll is not None else Path(f"{scenes[0].stem}-roll")
    # Before the renders: a roll folder that cannot be made or written.
    check_folder(roll if arguments.roll is None else arguments.roll)
    journal = Journal.open(roll)
    header = journal.header()
    if header is not None and not arguments.resume:
        raise PortrayError(
            f"{roll}: this roll folder already holds a shoot: add --resume to finish it, or "
            "give another --roll"
        )
    if arguments.resume and header is None:
        raise PortrayError(f"{roll}: there is no shoot here to resume")
    if header is not None:
        # Journals before several scenes per roll name one "scene".
        shot = header.get("scenes") or [header.get("scene")]
        if shot != [str(scene) for scene in scenes]:
            raise PortrayError(
                f"{roll}: this roll holds a shoot of {', '.join(map(str, shot))}, not "
                + ", ".join(map(str, scenes))
            )
        arguments.frames = header["pictures"] // len(scenes)
        arguments.framebuffer = header.get("framebuffer", arguments.framebuffer)
        arguments.profile = header.get("profile") or arguments.profile
    if not (arguments.sim_speed > 0):
        raise PortrayError("--sim-speed must be positive")
    check_rig_options(arguments)
    film = film_type(header["film"] if header else DEFAULT_FILM)
    pictures = len(scenes) * arguments.frames
    # Before the renders: pictures that the roll cannot hold.
    _check_roll_length(journal, film, scenes, arguments.frames)
    profile = load_profile(arguments.profile or "film-recorder")
    # Every picture is rendered before anything is exposed.
    results = _render_all(scenes, arguments.scheduler, quiet=arguments.quiet)
    # The roll folder appears only once there is a picture to shoot.
    make_roll_folder(roll)
    _log_to(roll / "shoot.log")
    # Frame buffers hold 8 bits per channel, whatever the profile's depth;
    # one picture per scene, shown on each of its frames.
    codes = np.stack(
        [xyz_to_device_codes(result.xyz, profile, result.white, bits=8) for result in results]
    )
    exposures = ProgressBar(f"exposing {pictures} frame(s)")
    done = [0]

    def exposed() -> None:
        done[0] += 1
        exposures(done[0], 3 * pictures)

    def job(rig: Rig) -> tuple[ShootResult, list[Path]]:
        outcome = Shoot(
            rig.recorder,
            rig.framebuffer,
            journal,
            codes,
            pictures,
            film,
            on_exposure=exposed,
            description={
                "scenes": [str(scene) for scene in scenes],
                "framebuffer": arguments.framebuffer,
                "profile": arguments.profile,
            },
        ).run()
        if rig.camera is not None and rig.camera.roll is not None:
            return outcome, write_roll_files(roll, rig.camera.roll)
        return outcome, []

    try:
        outcome, written = shoot_on_rig(
            arguments, roll, journal, job, lambda missing: _scenes_of(missing, scenes, pictures)
        )
    finally:
        exposures.close()
    import json

    summary = roll_summary(journal)
    write_text_atomically(roll / "roll.json", json.dumps(summary, indent=1) + "\n")
    if not arguments.quiet:
        frames = ", ".join(
            f"picture {p + 1} on frame {f}" for p, f in sorted(outcome.frames.items())
        )
        spoiled = f"; spoiled frames {sorted(outcome.spoiled)}" if outcome.spoiled else ""
        slides = f"; developed slides in {roll}" if written else ""
        names = ", ".join(scene.name for scene in scenes)
        print(f"shot {names}: {frames}{spoiled}{slides}")
    return 0


def _render_all(scenes: list[Path], scheduler: str | None, quiet: bool = False) -> list[Any]:
    """Every scene at the frame buffer's 512 x 512, in process or on a Dask
    cluster; nothing is returned unless every render is complete."""
    from portray.progress import ProgressBar
    from portray.rendering import RenderSettings, load_compiled, render_compiled

    settings = RenderSettings(width=512, height=512)
    compiled = [load_compiled(scene) for scene in scenes]
    label = f"rendering {scenes[0].name}" + (
        f" and {len(scenes) - 1} more" if len(scenes) > 1 else ""
    )
    bar = ProgressBar(label)
    try:
        if scheduler is None:
            results = []
            for number, scene in enumerate(compiled):

                def progress(done: int, total: int, number: int = number) -> None:
                    bar(number * total + done, len(compiled) * total)

                results.append(render_compiled(scene, settings, progress=progress))
            return results
        from portray.distributed import Cluster

        with Cluster(scheduler) as cluster:
            if not quiet:
                print(cluster.describe(), file=sys.stderr)
            return cluster.render([(scene, settings) for scene in compiled], progress=bar)
    finally:
        bar.close()


def _check_roll_length(journal: Any, film: Any, scenes: list[Path], frames: int) -> None:
    """Refuses, before anything is rendered, more pictures than the roll
    can hold: a new roll's length, or what a resumed roll has left. Counted
    without listing the pictures, so that any --frames is answered at once."""
    pictures = len(scenes) * frames
    done = {picture for picture in journal.done_pictures() if 0 <= picture < pictures}
    missing = pictures - len(done)
    left = journal.frames_left()
    if left is None and missing > film.frames:
        raise PortrayError(
            f"{pictures} pictures ({len(scenes)} scene(s) x --frames {frames}) do not fit on "
            f"one roll: {film.name} has {film.frames} frames; shoot at most {film.frames} "
            "pictures into this roll folder and the rest into another"
        )
    if left is not None and missing > left:
        raise PortrayError(
            f"{journal.path.parent}: the roll has {left} frame(s) left for "
            f"{missing} picture(s) still to shoot: load a new roll of film and shoot "
            f"{_scenes_not_done(done, scenes, frames)} into a new roll folder"
        )


def _scenes_of(missing: list[int], scenes: list[Path], pictures: int) -> str:
    """Which scenes the ``missing`` pictures show, and on how many frames."""
    frames = pictures // len(scenes)
    counts: dict[Path, int] = {}
    for picture in missing:
        scene = scenes[picture // frames]
        counts[scene] = counts.get(scene, 0) + 1
    return ", ".join(f"{scene} (--frames {count})" for scene, count in counts.items())


def _scenes_not_done(done: set[int], scenes: list[Path], frames: int) -> str:
    """As :func:`_scenes_of` for the pictures not ``done``, counted without
    listing them."""
    counts: dict[Path, int] = {}
    for index, scene in enumerate(scenes):
        shot = sum(1 for picture in done if picture // frames == index)
        if frames - shot:
            counts[scene] = counts.get(scene, 0) + frames - shot
    return ", ".join(f"{scene} (--frames {count})" for scene, count in counts.items())


def make_roll_folder(roll: Path) -> None:
    try:
        roll.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise PortrayError(f"{roll}: cannot make the roll folder: {error.strerror}") from None


def check_rig_options(arguments: argparse.Namespace) -> None:
    """Options naming devices that do not go together, before any work."""
    from devices.errors import DeviceError
    from devices.usb_transport import parse_usb_id

    port, usb = arguments.framebuffer_port, arguments.framebuffer_usb
    if not arguments.port:
        if port or usb:
            raise PortrayError(
                "--framebuffer-port and --framebuffer-usb go with a real recorder's --port"
            )
        return
    if arguments.framebuffer == "fb8":
        if not port:
            raise PortrayError(
                "a real 8-bit frame buffer needs its serial port: add --framebuffer-port"
            )
        if usb:
            raise PortrayError("--framebuffer-usb names a Comtal, not the 8-bit frame buffer")
    elif port:
        raise PortrayError(
            "--framebuffer-port is the 8-bit frame buffer's serial port: add --framebuffer fb8 "
            "(a Comtal is found by its USB ids, --framebuffer-usb)"
        )
    elif usb:
        try:
            parse_usb_id(usb)
        except DeviceError as error:
            raise PortrayError(f"--framebuffer-usb {error}") from None


def shoot_on_rig(
    arguments: argparse.Namespace,
    roll: Path,
    journal: Any,
    job: Callable[[Any], T],
    missing: Callable[[list[int]], str],
) -> T:
    """Runs ``job`` on the rig the options name. Every way a shoot stops
    becomes one message with one next step: fix the device and resume,
    or, when the roll cannot hold the rest, shoot ``missing(pictures)``
    on a new roll."""
    from devices.errors import DeviceError
    from recorder.shoot import OutOfFilm

    try:
        rig = _rig(arguments, roll)
    except DeviceError as error:
        raise PortrayError(
            f"{error}: check the port and USB options and that the devices are connected and "
            "switched on"
        ) from None
    try:
        with rig:
            return job(rig)
    except OutOfFilm as error:
        raise PortrayError(
            f"{error}: load a new roll of film and shoot {missing(error.missing)} into a new "
            "roll folder"
        ) from None
    except DeviceError as error:
        # A simulated recorder that could not keep its film fell silent: the
        # driver only saw the silence.
        cause = rig.camera_failure() or error
        if journal.header() is None:
            raise PortrayError(f"{cause}; nothing was shot: put that right and run again") from None
        raise PortrayError(
            f"{cause}; put that right and run the same command again with --resume (the "
            f"journal {journal.path} keeps what was done)"
        ) from None
    except KeyboardInterrupt:
        if journal.header() is not None:
            print(
                f"portray: the shoot stopped; run the same command with --resume to finish it "
                f"(the journal {journal.path} keeps what was done)",
                file=sys.stderr,
            )
        raise


def _rig(arguments: argparse.Namespace, roll: Path) -> Any:
    from recorder.rig import StoppableClock, hardware_rig, simulated_rig

    check_rig_options(arguments)
    if arguments.port:
        return hardware_rig(
            arguments.port,
            arguments.framebuffer,
            arguments.framebuffer_port,
            arguments.framebuffer_usb,
        )
    return simulated_rig(roll, arguments.framebuffer, clock=StoppableClock(arguments.sim_speed))


def _log_to(path: Path) -> None:
    # Here, not at the top: every portray command imports this module.
    import logging

    class QuietFileHandler(logging.FileHandler):
        """The log is a record for people; the journal is the shoot's own.
        A log that cannot be written (a full disk) is not a reason to stop,
        nor to print a traceback for each line."""

        def handleError(self, record: logging.LogRecord) -> None:
            pass

    handler = QuietFileHandler(path, encoding="utf-8", delay=True)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    for name in ("devices", "recorder"):
        logger = logging.getLogger(name)
        logger.setLevel(logging.INFO)
        logger.addHandler(handler)
