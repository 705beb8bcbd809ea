"""The calibration's photographs, format by format: the whole simulated
session (recorder, film, camera) run through 16-bit TIFF, 8-bit PNG,
camera RAW (DNG) and JPEG at qualities 75, 95 and 98, and judged against
the simulator's truth on the 24 verification colours (ΔE00).

Two ablations show what sets the JPEG path's limit:
- ``ordinary decode``: the JPEGs read by libjpeg's integer decoder (the
  path before calibration.jpeg), whose patch means are posterized to whole
  codes, since the camera's JPEG removed the noise that would dither them;
- a camera whose JPEG curve is not sRGB (sRGB ** 1.05 with an S-curve of
  0.25), read with its curve estimated from the chart's grey row and with
  sRGB assumed, with and without the transparency reference's measured
  colours (without them, the camera is characterised on the ColorChecker
  by a 3 x 3 matrix, which cannot absorb a wrong curve).

    python bench/calibration_jpeg.py [--jobs 2]

prints a Markdown table for bench/RESULTS.md."""

from __future__ import annotations

import argparse
import multiprocessing
import time
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Case:
    label: str
    suffix: str
    quality: int | None = None
    camera_tone: tuple[float, float] = (1.0, 0.0)
    ordinary_decode: bool = False
    assume_srgb: bool = False
    reference: bool = True


CASES = (
    Case("16-bit linear TIFF", ".tif"),
    Case("8-bit sRGB PNG", ".png"),
    Case("camera RAW (14-bit DNG)", ".dng"),
    Case("JPEG q98 (OpenImageIO's default)", ".jpg"),
    Case("JPEG q95", ".jpg", 95),
    Case("JPEG q75", ".jpg", 75),
    Case("JPEG q98, ordinary decode", ".jpg", ordinary_decode=True),
    Case("JPEG q95, ordinary decode", ".jpg", 95, ordinary_decode=True),
    Case("JPEG q75, ordinary decode", ".jpg", 75, ordinary_decode=True),
    Case("JPEG q95, camera curve, estimated", ".jpg", 95, (1.05, 0.25)),
    Case("JPEG q95, camera curve, sRGB assumed", ".jpg", 95, (1.05, 0.25), assume_srgb=True),
    Case("TIFF, no reference colours", ".tif", reference=False),
    Case(
        "JPEG q95, camera curve, estimated, no reference", ".jpg", 95, (1.05, 0.25), reference=False
    ),
    Case(
        "JPEG q95, camera curve, sRGB assumed, no reference",
        ".jpg",
        95,
        (1.05, 0.25),
        assume_srgb=True,
        reference=False,
    ),
)


def run(case: Case) -> tuple[Case, dict[str, float], str, float]:
    import calibration.jpeg
    import calibration.measure
    import calibration.session
    from calibration.cli import _verification_codes
    from calibration.session import run_simulated_session
    from calibration.tone import SRGB, ToneCurve
    from portray.display import load_profile

    # The ablations, each switching one part of the path off.
    jpeg: Any = calibration.jpeg
    measure: Any = calibration.measure
    session: Any = calibration.session
    if case.ordinary_decode:
        jpeg.decode_jpeg = lambda path: None
    if case.assume_srgb:
        measure.estimate_tone_curve = lambda codes: SRGB
    if not case.reference:
        session.save_reference_xyz = lambda *arguments: None
    start = load_profile("film-recorder")
    began = time.perf_counter()
    result = run_simulated_session(
        start,
        _verification_codes(start),
        suffix=case.suffix,
        tone=ToneCurve(*case.camera_tone),
        quality=case.quality,
    )
    seconds = time.perf_counter() - began
    figures = {}
    for name, values in (
        ("calibrated", result.delta_e_calibrated),
        ("camera", result.delta_e_camera),
    ):
        figures[f"{name}_mean"] = float(values.mean())
        figures[f"{name}_p95"] = float(np.percentile(values, 95))
        figures[f"{name}_max"] = float(values.max())
    tone = result.fitted.measurements.tone
    curve = "—" if tone is None else f"{tone.describe()} ({tone.residual:.2f})"
    return case, figures, curve, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    jobs = parser.parse_args().jobs
    print(
        "| photographs | calibrated ΔE00 mean / p95 / max | camera measurement alone "
        "mean / p95 / max | tone curve used (grey-row rms, codes) | s |"
    )
    print("|---|---|---|---|---|")
    # One process per session: the ablations patch module functions.
    # Spawned, not forked: rawpy's OpenMP deadlocks in a forked child.
    context = multiprocessing.get_context("spawn")
    with context.Pool(jobs, maxtasksperchild=1) as pool:
        for case, figures, curve, seconds in pool.imap(run, CASES):
            calibrated = " / ".join(
                f"{figures[f'calibrated_{k}']:.2f}" for k in ("mean", "p95", "max")
            )
            camera = " / ".join(f"{figures[f'camera_{k}']:.2f}" for k in ("mean", "p95", "max"))
            print(f"| {case.label} | {calibrated} | {camera} | {curve} | {seconds:.0f} |")


if __name__ == "__main__":
    main()
