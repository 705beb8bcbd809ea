"""``portray calibrate``: shoot the calibration targets, measure the
photographs of the slides, fit the recorder's profile, and report; or the
whole session on the simulated recorder and camera (docs/calibration.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from portray.command_options import add_quiet_option, add_rig_options
from portray.errors import PortrayError


def add_commands(commands: Any) -> None:
    """Adds the calibration's subcommands to the ``portray`` subparsers."""
    add_calibrate_command(commands)


# The options of a session's files and folders: flag, metavar, group, help.
PATH_OPTIONS = (
    (
        "--photos",
        "DIR",
        "real",
        "measure the photographs in DIR (in name order: ColorChecker, blank light box, then "
        "each slide)",
    ),
    (
        "--chart",
        "PHOTO",
        "real",
        "find and verify the ColorChecker in one photograph and print its 24 patches' linear "
        "camera RGB (check chart photographs before a session)",
    ),
    ("--session", "FILE", "real", "the session file (default DIR/session.json)"),
    (
        "--reference-xyz",
        "FILE",
        "real",
        "the transparency reference slide's measured colours (default DIR/reference-xyz.json "
        "if present; without, the camera is characterised on the ColorChecker)",
    ),
    (
        "--diagnostics",
        "DIR",
        "real",
        "write each slide photograph with its markers and sampled patches drawn on it, and the "
        "chart photograph with its 24 sampled squares numbered",
    ),
    (
        "--keep-photos",
        "DIR",
        "simulated",
        "keep the simulated photographs (and session files) in DIR; --photos DIR reads them again",
    ),
)


def _jpeg_quality(text: str) -> int:
    """A JPEG quality from the command line, 1 to 100."""
    try:
        quality = int(text)
    except ValueError:
        quality = 0
    if not 1 <= quality <= 100:
        raise argparse.ArgumentTypeError(f"{text!r}: a JPEG quality is a whole number 1-100")
    return quality


def add_calibrate_command(commands: Any) -> None:
    """Adds ``portray calibrate``."""
    calibrate = commands.add_parser(
        "calibrate",
        help="calibrate the film recorder: shoot, photograph and measure targets, fit a profile",
        description=(
            "Calibrate the film recorder. With --shoot-targets ROLL the target slides are shot "
            "(on the recorder at --port, or the simulated one) and the session file written; "
            "photograph the developed slides on a light box as it says, then run with --photos "
            "DIR to measure the photographs and write the profile. Without either, the whole "
            "session runs on the simulated recorder and camera and is judged against the "
            "simulator's ground truth. Prints mean, 95th percentile and max CIEDE2000 on the "
            "fitting set and on the verification colours (the 24 ColorChecker colours, never "
            "fitted), the grey balance and the white point, and writes a report beside the "
            "profile: a picture (PNG) and a one-page HTML file. With --chart PHOTO it finds and "
            "verifies the ColorChecker in "
            "one photograph and prints its 24 patches, as --photos reads them."
        ),
    )
    real = calibrate.add_argument_group("a session on real hardware")
    groups = {"real": real, "simulated": calibrate.add_argument_group("the simulated session")}
    real.add_argument(
        "--shoot-targets",
        metavar="ROLL",
        help="shoot the target slides into the roll folder ROLL and write ROLL/session.json",
    )
    add_rig_options(calibrate, ports=real)
    real.add_argument("--resume", action="store_true", help="finish a target shoot cut short")
    calibrate.add_argument("-o", "--output", metavar="PROFILE", help="the profile to write (.json)")
    calibrate.add_argument(
        "--report",
        metavar="PNG",
        help="the report picture: the verification patches with their ΔE00, ΔE00 bars, the "
        "figures in words and the photographs' thumbnails; a one-page HTML report is written "
        "beside it (PNG.html; default: beside -o, PROFILE.png and PROFILE.html)",
    )
    for flag, metavar, group, text in PATH_OPTIONS:
        groups[group].add_argument(flag, metavar=metavar, help=text)
    real.add_argument(
        "--json", action="store_true", help="with --chart: print one JSON object, not a table"
    )
    for flag, choices, group, text in (
        (
            "--photo-encoding",
            ("auto", "linear", "srgb"),
            "real",
            "how the photographs' values are encoded (auto: 8-bit files sRGB, others linear)",
        ),
        (
            "--photo-format",
            ("tif", "jpg", "png", "dng"),
            "simulated",
            "the simulated camera's files: 16-bit linear TIFF, 8-bit JPEG or PNG, or a 14-bit "
            "RAW (DNG) (default tif)",
        ),
        (
            "--photo-tone",
            ("srgb", "camera"),
            "simulated",
            "the simulated camera's 8-bit tone curve: plain sRGB, or a camera's own (sRGB ** 1.05 "
            "with an S-curve of 0.25), which --photos estimates from the chart (default srgb)",
        ),
    ):
        groups[group].add_argument(flag, choices=choices, default=choices[0], help=text)
    groups["simulated"].add_argument(
        "--photo-quality",
        type=_jpeg_quality,
        metavar="Q",
        help="with --photo-format jpg: the JPEG quality, 1-100 (default OpenImageIO's, 98)",
    )
    calibrate.add_argument(
        "--sim-speed",
        type=float,
        default=1e9,
        metavar="X",
        help="with --shoot-targets on the simulator: its clock's speed (default: no waiting)",
    )
    add_quiet_option(calibrate)
    calibrate.set_defaults(handler=run_calibrate)


def run_calibrate(arguments: argparse.Namespace) -> int:
    if arguments.chart:
        return _chart(arguments)
    if arguments.json:
        raise PortrayError("--json goes with --chart")
    if arguments.shoot_targets:
        for option in ("output", "photos", "keep_photos"):
            if getattr(arguments, option):
                flag = "--" + option.replace("_", "-")
                raise PortrayError(
                    f"--shoot-targets shoots the slides; {flag} goes with a later run"
                )
        return _shoot_targets(arguments)
    for option in ("port", "framebuffer_port", "framebuffer_usb", "resume"):
        if getattr(arguments, option):
            flag = "--" + option.replace("_", "-")
            raise PortrayError(f"{flag} goes with --shoot-targets")
    if not arguments.output:
        raise PortrayError("give the profile to write with -o PROFILE.json")
    output = Path(arguments.output)
    if output.suffix.lower() != ".json":
        raise PortrayError(f"{output}: a profile is written as .json")
    report = Path(arguments.report) if arguments.report is not None else output.with_suffix(".png")
    _check_outputs(arguments, output, report)
    if arguments.photos:
        if arguments.keep_photos:
            raise PortrayError("--keep-photos keeps simulated photographs; --photos reads yours")
        if arguments.photo_quality is not None or arguments.photo_tone != "srgb":
            raise PortrayError(
                "--photo-quality and --photo-tone make the simulated camera's photographs; "
                "--photos reads yours"
            )
        return _from_photos(arguments, output, report)
    if arguments.photo_quality is not None and arguments.photo_format != "jpg":
        raise PortrayError("--photo-quality goes with --photo-format jpg")
    for option in ("session", "reference_xyz", "diagnostics"):
        if getattr(arguments, option):
            flag = "--" + option.replace("_", "-")
            raise PortrayError(f"{flag} goes with --photos")
    return _simulated(arguments, output, report)


# What a --chart run takes no part in.
CHART_ALONE = (
    "output",
    "report",
    "photos",
    "shoot_targets",
    "keep_photos",
    "session",
    "reference_xyz",
    "port",
    "framebuffer_port",
    "framebuffer_usb",
    "resume",
)


def _chart(arguments: argparse.Namespace) -> int:
    """``--chart PHOTO``: the verified ColorChecker's patches, as JSON or a table."""
    import json

    from calibration.chart import measure_chart

    for option in CHART_ALONE:
        if getattr(arguments, option):
            flag = "--" + option.replace("_", "-")
            raise PortrayError(f"--chart checks one chart photograph; {flag} goes with another run")
    diagnostics = Path(arguments.diagnostics) if arguments.diagnostics else None
    reading = measure_chart(Path(arguments.chart), arguments.photo_encoding, diagnostics)
    if arguments.json:
        print(json.dumps(reading.to_json()))
    elif not arguments.quiet:
        print(reading.table())
    return 0


def _check_outputs(arguments: argparse.Namespace, output: Path, report: Path) -> None:
    """Before the session, which takes a while: the profile, the report and
    the folders asked for can all be written."""
    from calibration.report import html_path
    from portray.atomic import check_folder, check_writable
    from portray.imageio import check_image_name

    check_writable(arguments.output)
    check_writable(report if arguments.report is None else arguments.report)
    check_image_name(report)
    check_writable(html_path(report))
    for folder in (arguments.keep_photos, arguments.diagnostics):
        if folder:
            check_folder(folder)


def _verification_codes(profile: Any) -> Any:
    """The 24 ColorChecker colours in the code values ``profile`` gives them."""
    from calibration import spectra
    from portray.display import xyz_to_device_codes

    _, reflectances = spectra.colorchecker()
    wanted = xyz_to_device_codes(
        spectra.xyz_under_light_box(reflectances), profile, spectra.light_box_white()
    )
    return wanted.astype(int)


def _simulated(arguments: argparse.Namespace, output: Path, report: Path) -> int:
    import tempfile
    from dataclasses import replace

    from calibration.report import SIMULATOR_TRUTH, in_words, session_report, write_report
    from calibration.session import SIMULATED_TONES, run_simulated_session
    from portray.atomic import atomic_group
    from portray.display import load_profile, write_profile

    start = load_profile("film-recorder")
    keep = Path(arguments.keep_photos) if arguments.keep_photos else None
    # The photographs outlive the session until the report's thumbnails
    # are made from them.
    with tempfile.TemporaryDirectory() as temporary:
        result = run_simulated_session(
            start,
            _verification_codes(start),
            photos=keep or Path(temporary),
            suffix="." + arguments.photo_format,
            framebuffer=arguments.framebuffer,
            tone=SIMULATED_TONES[arguments.photo_tone],
            quality=arguments.photo_quality,
        )
        if keep is None:
            record = {**result.profile.extra["calibration"], "photos": "simulated (not kept)"}
            profile = replace(result.profile, extra={"calibration": record})
            result = replace(result, fitted=replace(result.fitted, profile=profile))
        data = session_report(
            result.fitted,
            result.verification_truth,
            result.delta_e_calibrated,
            result.delta_e_uncalibrated,
            SIMULATOR_TRUTH,
            notes=(f"The camera's measurement alone: {in_words(result.delta_e_camera)}",),
        )
    with atomic_group() as files:
        write_report(report, data, files)
        write_profile(output, result.profile, files)
    if not arguments.quiet:
        print("verification colours against the simulator's truth:")
        for label, values in (
            ("calibrated", result.delta_e_calibrated),
            ("uncalibrated (placeholder profile)", result.delta_e_uncalibrated),
            ("camera measurement alone", result.delta_e_camera),
        ):
            print(f"  {label}: {in_words(values)}")
        _print_fit(result.fitted, output, report, keep)
    return 0


def _from_photos(arguments: argparse.Namespace, output: Path, report: Path) -> int:
    import numpy as np

    from calibration.report import (
        MEASUREMENTS,
        session_report,
        verification_delta_e,
        write_report,
    )
    from calibration.session import calibrate_from_photos
    from portray.atomic import atomic_group
    from portray.display import load_profile, write_profile

    folder = Path(arguments.photos)
    fitted = calibrate_from_photos(
        folder,
        Path(arguments.session) if arguments.session else None,
        Path(arguments.reference_xyz) if arguments.reference_xyz else None,
        arguments.photo_encoding,
        Path(arguments.diagnostics) if arguments.diagnostics else None,
    )
    measured = fitted.measurements
    rows = np.array(measured.groups) == "verification"
    white = measured.group_xyz("grid")[-1]
    # What the recorder did before calibration, judged the same way.
    uncalibrated = verification_delta_e(load_profile("film-recorder"), measured)
    data = session_report(
        fitted,
        measured.xyz[rows] / white[1],
        fitted.delta_e_verification,
        uncalibrated,
        MEASUREMENTS,
        arguments.photo_encoding,
    )
    with atomic_group() as files:
        write_report(report, data, files)
        write_profile(output, fitted.profile, files)
    if not arguments.quiet:
        print(f"camera characterised on {measured.camera_source}")
        _print_fit(fitted, output, report, None)
    return 0


def _print_fit(fitted: Any, output: Path, report: Path, photos: Path | None) -> None:
    from calibration.report import html_path, in_words

    tone = fitted.measurements.tone
    if tone is not None:
        print(
            f"8-bit photographs' tone curve (from the chart's grey row): {tone.describe()}, "
            f"the greys met to {tone.residual:.2f} codes rms"
        )
    print("the profile against the photographs' measurements:")
    print(
        "  fitting set (grid, ramps, wedge, primaries, spread): " + in_words(fitted.delta_e_fitting)
    )
    print(f"  verification set (never fitted): {in_words(fitted.delta_e_verification)}")
    print(
        f"  shaper-and-matrix part alone on what it was fitted to: "
        f"{in_words(fitted.delta_e_shaper)} (the 3-D table carries the rest)"
    )
    grey = fitted.grey_chroma
    print(
        f"grey balance: neutral greys encoded and shown have chroma C* mean {grey.mean():.2f}, "
        f"max {grey.max():.2f}"
    )
    flagged = fitted.measurements.flagged
    if flagged:
        print(f"{len(flagged)} uneven patch(es) measured anyway: " + "; ".join(flagged[:5]))
    white = fitted.profile.white
    kept = f"; the photographs are in {photos}" if photos else ""
    print(
        f"white point x, y = {white[0]:.4f}, {white[1]:.4f}; wrote {output}, {report} and "
        f"{html_path(report)}{kept}"
    )


# The journal's name for a shoot of the calibration targets.
TARGETS_JOB = "calibration targets"


def _shoot_targets(arguments: argparse.Namespace) -> int:
    """Shoots the session's sheets, a frame each, and writes the session
    file and the sheets' pictures into the roll folder."""
    from calibration.layout import plan_session, save_session
    from portray.display import load_profile
    from portray.imageio import write_image
    from portray.progress import ProgressBar
    from recorder.films import FILMS
    from recorder.roll_folder import (
        RigChoice,
        ShootInterrupted,
        make_roll_folder,
        open_roll,
        shoot_pictures,
    )

    roll = Path(arguments.shoot_targets)
    journal = open_roll(
        roll,
        arguments.resume,
        job=TARGETS_JOB,
        what="calibration target shoot",
        other="another folder",
    )
    header = journal.header()
    # A resumed shoot shows its sheets on the frame buffer it began with.
    framebuffer = arguments.framebuffer
    if header is not None:
        framebuffer = header.get("framebuffer", framebuffer)
    rig = RigChoice(
        framebuffer,
        arguments.port,
        arguments.framebuffer_port,
        arguments.framebuffer_usb,
        arguments.sim_speed,
    )
    rig.check()
    layout = plan_session(
        _verification_codes(load_profile("film-recorder")), framebuffer=rig.framebuffer
    )
    make_roll_folder(roll)
    save_session(roll / "session.json", layout)
    pictures = layout.pictures()
    for sheet, picture in zip(layout.sheets, pictures, strict=True):
        write_image(roll / f"target-sheet-{sheet.index + 1}.png", picture)
    bar = ProgressBar(f"exposing {len(pictures)} target slides")
    try:
        outcome = shoot_pictures(
            roll,
            journal,
            pictures,
            len(pictures),
            FILMS[layout.film],
            rig,
            description={"job": TARGETS_JOB, "framebuffer": rig.framebuffer},
            missing=_sheets,
            on_exposure=bar,
        )
    except ShootInterrupted as stopped:
        print(f"portray: {stopped}", file=sys.stderr)
        raise
    finally:
        bar.close()
    if not arguments.quiet:
        frames = ", ".join(f"sheet {p + 1} on frame {f}" for p, f in sorted(outcome.frames.items()))
        print(f"shot the calibration targets: {frames}")
        print("Develop the film, then photograph on the light box, with one fixed exposure and")
        print("white balance, the camera square to the light box, into one folder, in name order:")
        for number, what in enumerate(layout.photo_names(), 1):
            print(f"  {number}. {what}")
        print(f"Copy {roll / 'session.json'} into that folder. If the transparency reference's")
        print("colours were measured (XYZ on the light box, bare light box Y = 1), save them as")
        print("reference-xyz.json there; then run: portray calibrate --photos DIR -o profile.json")
    return 0


def _sheets(missing: list[int]) -> str:
    """The target sheets a new roll must take."""
    return "the target sheets (" + ", ".join(str(sheet + 1) for sheet in missing) + ")"
