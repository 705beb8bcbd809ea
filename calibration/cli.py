"""``portray calibrate``: a calibration session on the simulated recorder
and camera, its report, and the profile it fits (see docs/calibration.md)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from portray.errors import PortrayError


def add_commands(commands: Any) -> None:
    calibrate = commands.add_parser(
        "calibrate",
        help="calibrate the film recorder: shoot, photograph and measure targets, fit a profile",
        description=(
            "Run a calibration session on the simulated Matrix 3000 and camera: the camera is "
            "characterised on a transparency target of the same film, an 11x11x11 grid target is "
            "shot, photographed and measured, and the recorder's 3-D table profile is written. "
            "Prints mean, 95th percentile and max CIEDE2000 on the verification colours (the "
            "24 ColorChecker colours, never fitted) against the simulator's ground truth, "
            "calibrated and uncalibrated, and writes a PNG of the verification patches."
        ),
    )
    calibrate.add_argument("--recorder", choices=("matrix3000",), default="matrix3000")
    calibrate.add_argument(
        "-o", "--output", required=True, metavar="PROFILE", help="the profile to write (.json)"
    )
    calibrate.add_argument(
        "--report",
        metavar="PNG",
        help="verification patches and ΔE00 bars (default: beside the profile)",
    )
    calibrate.add_argument("-q", "--quiet", action="store_true", help="print only errors")
    calibrate.set_defaults(handler=run_calibrate)


def run_calibrate(arguments: argparse.Namespace) -> int:
    import numpy as np

    from calibration import spectra
    from calibration.session import run_simulated_session
    from portray.display import load_profile, write_profile, xyz_to_device_codes

    output = Path(arguments.output)
    if output.suffix.lower() != ".json":
        raise PortrayError(f"{output}: a profile is written as .json")
    report = Path(arguments.report) if arguments.report else output.with_suffix(".png")
    start = load_profile("film-recorder")
    _, reflectances = spectra.colorchecker()
    wanted = xyz_to_device_codes(
        spectra.xyz_under_light_box(reflectances), start, spectra.light_box_white()
    )
    result = run_simulated_session(start, wanted.astype(int))
    write_profile(output, result.profile)
    _write_report(report, result)
    if not arguments.quiet:
        for label, values in (
            ("calibrated", result.delta_e_calibrated),
            ("uncalibrated (placeholder profile)", result.delta_e_uncalibrated),
            ("camera measurement alone", result.delta_e_camera),
        ):
            print(
                f"{label}: ΔE00 mean {values.mean():.2f}, 95th percentile "
                f"{np.percentile(values, 95):.2f}, max {values.max():.2f} (24 verification colours)"
            )
        fit = result.delta_e_fit
        print(
            f"shaper-and-matrix part on the {len(fit)} grid colours it was fitted to: ΔE00 mean "
            f"{fit.mean():.2f}, 95th percentile {np.percentile(fit, 95):.2f}, max {fit.max():.2f} "
            "(the 3-D table carries the rest)"
        )
        grey = result.grey_chroma
        print(
            f"grey balance: neutral greys encoded and shown have chroma C* mean {grey.mean():.2f}, "
            f"max {grey.max():.2f}"
        )
        white = result.profile.white
        print(f"white point x, y = {white[0]:.4f}, {white[1]:.4f}; wrote {output} and {report}")
    return 0


def _write_report(path: Path, result: Any) -> None:
    """Per verification colour: the slide's true colour (top) and what the
    calibrated profile predicts for it (bottom), as sRGB, and bars of the
    ΔE00, uncalibrated (red, left) and calibrated (blue, right), 10 pixels
    per unit."""
    import numpy as np

    from portray.display import device_codes_to_xyz, load_profile, xyz_to_device_codes
    from portray.imageio import write_image

    srgb = load_profile("srgb")
    codes = result.verification_codes.astype(np.uint8)
    predicted = device_codes_to_xyz(codes, result.profile, 8, scene_white=None)
    white = device_codes_to_xyz(np.full((1, 3), 255, np.uint8), result.profile, 8, None)[0]
    shown = xyz_to_device_codes(predicted / white[1], srgb, white / white[1])
    true = xyz_to_device_codes(result.verification_truth, srgb, white / white[1])
    size, bar_height = 48, 80
    picture = np.full((size * 2 + bar_height + 12, len(codes) * (size + 4) + 4, 3), 255, np.uint8)
    for index, (colour_codes, delta) in enumerate(
        zip(shown, result.delta_e_calibrated, strict=True)
    ):
        left = 4 + index * (size + 4)
        picture[4 : 4 + size, left : left + size] = true[index]
        uncalibrated = min(bar_height, round(result.delta_e_uncalibrated[index] * 10))
        calibrated = min(bar_height, round(delta * 10))
        base = 8 + size + bar_height
        picture[base - uncalibrated : base, left : left + size // 2] = (200, 120, 120)
        picture[base - calibrated : base, left + size // 2 : left + size] = (60, 110, 200)
        picture[base + 2 : base + 2 + size, left : left + size] = colour_codes
    write_image(path, picture)
