"""``portray shoot``: render scenes and photograph them onto film with a
film recorder, one slide per frame, or a sequence of frames onto
motion-picture film on an animation camera back. The job is :func:`recorder.shoot`;
this module reads its options and prints what it did. Also ``portray sim
serve`` (:func:`recorder.serve.serve`): the simulated devices, the
recorder's film physics among them, for other programs to talk to."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from portray.command_options import (
    add_quiet_option,
    add_rig_options,
    add_scheduler_option,
    baud_rate,
    positive_int,
)

if TYPE_CHECKING:
    from portray.progress import ProgressBar


def add_commands(commands: Any) -> None:
    """Adds the recorder's subcommands to the ``portray`` subparsers."""
    add_shoot_command(commands)


def add_sim_command(commands: Any) -> None:
    """Adds ``portray sim serve`` (the ``portray.commands`` entry point ``sim``)."""
    sim = commands.add_parser("sim", help="simulated devices", description="Simulated devices.")
    actions = sim.add_subparsers(dest="action", metavar="ACTION", required=True)
    serve = actions.add_parser(
        "serve",
        help="run a simulated device for other programs to talk to",
        description=(
            "Run a simulated device behind a pseudo-terminal until stopped (Ctrl-C): fb8, the "
            "8-bit frame buffer; comtal, the Comtal's USB bulk channel as a byte stream; "
            "matrix3000, the film recorder. Each device's port is printed as 'NAME simulator "
            "on PORT', and any serial program can open it, e.g. python -m serial.tools.miniterm "
            "PORT, then type ID (fb8) or V (matrix3000) and Enter. See docs/protocols/."
        ),
    )
    serve.add_argument("device", choices=("fb8", "comtal", "matrix3000"))
    serve.add_argument(
        "--baud",
        type=baud_rate,
        default=None,
        help="fb8: pace input and replies at this line rate, with real settle times "
        "(default: at once)",
    )
    serve.add_argument(
        "--framebuffer",
        choices=("fb8", "comtal"),
        help="matrix3000: also serve this frame buffer, whose video the recorder's CRT shows "
        "(default: no video signal)",
    )
    serve.add_argument(
        "--roll", metavar="DIR", help="matrix3000: keep the film in DIR (default: in memory)"
    )
    serve.add_argument(
        "--camera-back",
        choices=("still", "16mm", "35mm"),
        default="still",
        help="matrix3000: the camera back fitted: still (35 mm slides, the default), or the 16 mm "
        "or 35 mm animation back",
    )
    serve.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="X",
        help="matrix3000: run the recorder's clock X times real time (default 1)",
    )
    serve.add_argument(
        "--faults",
        default="",
        metavar="SPEC",
        help="fault injection, e.g. drop_byte=1e-4,busy=0.01,seed=1",
    )
    serve.add_argument("--video", metavar="IMAGE", help="save the video picture when stopped")
    serve.set_defaults(handler=run_sim_serve)


_SERVE_OPTIONS = ("framebuffer", "roll", "speed", "baud", "faults", "video", "camera_back")


def run_sim_serve(arguments: argparse.Namespace) -> int:
    """``portray sim serve``: each served device's port on standard output,
    how to open it on standard error, until stopped."""
    from portray.device_commands import check_video_name
    from recorder.serve import serve

    if arguments.video is not None:
        check_video_name(arguments.video)

    def ready(served: list[tuple[str, str, str]]) -> None:
        for name, port, _ in served:
            print(f"{name} simulator on {port}", flush=True)
        for name, _, hint in served:
            print(f"{name}: open it with: {hint}", file=sys.stderr)
        print("Ctrl-C here stops it", file=sys.stderr, flush=True)

    # The options are named as serve's keywords.
    options = {name: getattr(arguments, name) for name in _SERVE_OPTIONS}
    serve(arguments.device, on_ready=ready, **options)
    if arguments.video:
        print(f"wrote {arguments.video}", file=sys.stderr)
    return 0


def add_shoot_command(commands: Any) -> None:
    """Adds ``portray shoot``."""
    shoot = commands.add_parser(
        "shoot",
        help="render a scene and expose it onto film with a film recorder (real or simulated)",
        description=(
            "Render a scene, map it to the recorder's channel space (--profile, default the "
            "film's: film-recorder for slides, film-recorder-vision3 on a camera back), and "
            "for each frame show the red, green and blue channels "
            "as grey on the frame buffer and expose each through the matching filter, then "
            "advance. A journal in the roll folder records every step, so that a shoot cut "
            "short is finished with --resume without exposing anything twice. Without "
            "--port the simulated frame buffer and recorder are used and the developed slides "
            "are written to the roll folder. With an animation camera back (--camera-back "
            "16mm or 35mm) the film is a magazine of motion-picture film, and --sequence "
            "shoots a scene's frames one after another, each on its own frame."
        ),
    )
    shoot.add_argument(
        "scenes",
        nargs="+",
        metavar="SCENE",
        help="scene descriptions (.scn) or compiled scenes (.csd): each is one picture of the "
        "roll, shot on --frames frames",
    )
    add_rig_options(shoot)
    shoot.add_argument(
        "--profile",
        metavar="FILE",
        help="the recorder's display profile (default: the film's, film-recorder for slides, "
        "film-recorder-vision3 on a camera back)",
    )
    shoot.add_argument(
        "--frames", type=positive_int, default=1, help="slides of each scene (default 1)"
    )
    shoot.add_argument(
        "--camera-back",
        choices=("still", "16mm", "35mm"),
        default="still",
        help="the recorder's camera back: still (35 mm slides, the default), or the 16 mm or "
        "35 mm pin-registered animation back (motion-picture film in a magazine)",
    )
    shoot.add_argument(
        "--magazine",
        type=magazine_feet,
        metavar="LENGTH",
        help="an animation back's magazine: 100ft (the default) or 400ft",
    )
    shoot.add_argument(
        "--sequence",
        type=frame_sequence,
        metavar="FIRST-LAST",
        help="shoot frames FIRST to LAST of the scene, each on its own frame of film",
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
    add_scheduler_option(shoot, promise="every render finishes before the first exposure")
    add_quiet_option(shoot)
    shoot.set_defaults(handler=run_shoot)


def run_shoot(arguments: argparse.Namespace) -> int:
    """``portray shoot``: the job, its progress bars, and one line saying
    which frame holds each picture."""
    import recorder
    from portray.distributed import TlsFiles
    from recorder.roll_folder import ShootInterrupted

    scenes = [Path(name) for name in arguments.scenes]
    roll = arguments.roll if arguments.roll is not None else f"{scenes[0].stem}-roll"
    bars = StageBars()
    try:
        summary = recorder.shoot(
            scenes,
            roll,
            frames=arguments.frames,
            framebuffer=arguments.framebuffer,
            profile=arguments.profile,
            resume=arguments.resume,
            sim_speed=arguments.sim_speed,
            scheduler=arguments.scheduler,
            tls=TlsFiles(arguments.tls_ca_file, arguments.tls_cert, arguments.tls_key),
            port=arguments.port,
            framebuffer_port=arguments.framebuffer_port,
            framebuffer_usb=arguments.framebuffer_usb,
            camera_back=arguments.camera_back,
            magazine=arguments.magazine,
            sequence=arguments.sequence,
            on_progress=bars,
            on_scheduler=None if arguments.quiet else _say,
        )
    except ShootInterrupted as stopped:
        print(f"portray: {stopped}", file=sys.stderr)
        raise
    finally:
        bars.close()
    if not arguments.quiet:
        print(_shot(arguments, scenes, roll, summary))
    return 0


def _shot(
    arguments: argparse.Namespace, scenes: list[Path], roll: str, summary: dict[str, Any]
) -> str:
    """The one line saying which frame holds each picture (a resumed
    shoot's camera back and sequence are the journal's)."""
    from recorder.journal import Journal
    from recorder.sequence import frame_ranges

    header = Journal.open(Path(roll)).header() or {}
    motion_picture = header.get("camera_back", "still") != "still"
    spoiled = f"; spoiled frames {summary['spoiled']}" if summary["spoiled"] else ""
    names = ", ".join(scene.name for scene in scenes)
    # Only the simulated recorder's film is developed here.
    developed = "" if arguments.port else f"; developed slides in {Path(roll)}"
    held = summary["pictures"]
    if motion_picture or header.get("sequence"):
        frames = frame_ranges(sorted(held.values()))
        if not arguments.port and motion_picture:
            developed = f"; developed film in {Path(roll)}"
        return f"shot {names}: {len(held)} picture(s) on frames {frames}{spoiled}{developed}"
    frames_said = ", ".join(f"picture {int(p) + 1} on frame {f}" for p, f in held.items())
    return f"shot {names}: {frames_said}{spoiled}{developed}"


def magazine_feet(text: str) -> int:
    """``100ft`` or ``400ft`` (the ``ft`` may be left out): feet.

    Examples
    --------
    >>> magazine_feet("400ft"), magazine_feet("100")
    (400, 100)
    """
    number = text.strip().lower().removesuffix("ft")
    if number not in ("100", "400"):
        raise argparse.ArgumentTypeError(f"{text!r}: expected 100ft or 400ft")
    return int(number)


def frame_sequence(text: str) -> tuple[int, int]:
    """``FIRST-LAST``, the frames of a sequence shoot.

    Examples
    --------
    >>> frame_sequence("1-48")
    (1, 48)
    """
    from recorder.sequence import parse_sequence

    try:
        return parse_sequence(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


class StageBars:
    """A progress bar for each stage of a job (``on_progress``'s
    ``(stage, done, total)``), each finished when the next one begins."""

    def __init__(self) -> None:
        self.stage: str | None = None
        self.bar: ProgressBar | None = None

    def __call__(self, stage: str, done: int, total: int) -> None:
        from portray.progress import ProgressBar

        if self.bar is None or stage != self.stage:
            self.close()
            self.stage, self.bar = stage, ProgressBar(stage)
        self.bar(done, total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        self.stage = self.bar = None


def _say(line: str) -> None:
    print(line, file=sys.stderr)
