"""A calibration session: fitting the recorder's profile from measured
photographs, and the whole session on the simulated rig, where the
simulator's ground truth judges the result.

Colours are relative to the slide's white (the film at full code on the
light box), the way a profile describes a device.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from calibration.layout import (
    FITTING_GROUPS,
    SessionLayout,
    grid_codes,
    plan_session,
    save_reference_xyz,
    save_session,
)
from calibration.measure import SessionMeasurements, measure_photos
from calibration.sim.camera import Camera
from calibration.tone import SRGB, ToneCurve
from portray.display import DeviceProfile, TableProfile
from portray.errors import PortrayError

SESSION_FILE = "session.json"
# The simulated camera's 8-bit renderings (calibrate --photo-tone): plain
# sRGB, or a camera's own curve, as camera JPEG engines bend sRGB's.
SIMULATED_TONES = {"srgb": SRGB, "camera": ToneCurve(gamma=1.05, contrast=0.25)}
REFERENCE_FILE = "reference-xyz.json"
# The groups the shaper-and-matrix part is fitted to: the grid and the
# finer ramps along the axes and the neutral axis.
SHAPER_GROUPS = ("grid", "ramp-red", "ramp-green", "ramp-blue", "neutral")


def relative_lab(xyz: np.ndarray, white: np.ndarray) -> np.ndarray:
    from calibration.colour_science import colour as _colour

    colour = _colour()

    white = np.asarray(white, dtype=float)
    result: np.ndarray = colour.XYZ_to_Lab(xyz / white[1], illuminant=white[:2] / white.sum())
    return result


def delta_e(
    xyz: np.ndarray, reference: np.ndarray, white: np.ndarray, reference_white: np.ndarray
) -> np.ndarray:
    """CIEDE2000 between two sets of colours, each relative to its white."""
    from calibration.colour_science import colour as _colour

    result: np.ndarray = _colour().delta_E(
        relative_lab(xyz, white), relative_lab(reference, reference_white), method="CIE 2000"
    )
    return result


def profile_predicts(profile: DeviceProfile, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What ``profile`` says the device shows for 8-bit ``codes``, and its white."""
    from portray.display import device_codes_to_xyz

    shown = device_codes_to_xyz(codes.astype(np.uint8), profile, 8, scene_white=None)
    white = device_codes_to_xyz(np.full((1, 3), 255, np.uint8), profile, 8, None)[0]
    return shown, white


@dataclass(frozen=True)
class FittedSession:
    """The profile and how well it holds: against the measurements on the
    fitting set (the grid, ramps, wedge, primaries and spread colours) and
    on the verification set, which the fit never saw."""

    profile: TableProfile
    measurements: SessionMeasurements
    delta_e_fitting: np.ndarray
    delta_e_verification: np.ndarray
    # The shaper-and-matrix part alone on what it was fitted to.
    delta_e_shaper: np.ndarray
    grey_chroma: np.ndarray  # chroma of the profile's neutrals (grey balance)


def fit_session(
    layout: SessionLayout, measured: SessionMeasurements, name: str, provenance: dict[str, Any]
) -> FittedSession:
    """The recorder's 3-D table profile from a session's measurements."""
    from calibration.fit import fit_shaper_matrix, grey_balance

    side = layout.grid_side
    if not np.array_equal(measured.codes[np.array(measured.groups) == "grid"], grid_codes(side)):
        raise PortrayError(f"the session's grid is not the {side}^3 grid in table order")
    grid = measured.group_xyz("grid")
    white = grid[-1]
    if not (white[1] > 0):
        raise PortrayError("the slide's white (all codes 255) measured black: nothing to fit")
    table = np.maximum(grid / white[1], 0.0)
    # The shaper-and-matrix model gives the profile its primaries, white,
    # curves and black, and the table's inversion its first guess.
    shaper_rows = np.isin(measured.groups, SHAPER_GROUPS)
    shaper, delta_shaper = fit_shaper_matrix(
        measured.codes[shaper_rows],
        np.maximum(measured.xyz[shaper_rows] / white[1], 0.0),
        knots=side,
        evaluations=40,
    )
    profile = TableProfile.from_shaper(
        shaper.to_profile(
            name,
            description=f"The Matrix 3000 on {layout.film} film through the "
            f"{layout.framebuffer} frame buffer, calibrated by portray calibrate.",
            source="portray calibrate",
        ),
        table_size=side,
        table_xyz=tuple(float(v) for v in table.ravel()),
    )
    fitting = np.isin(measured.groups, FITTING_GROUPS)
    verification = np.array(measured.groups) == "verification"
    judged = {}
    for label, rows in (("fitting", fitting), ("verification", verification)):
        shown, shown_white = profile_predicts(profile, measured.codes[rows])
        judged[label] = delta_e(shown, measured.xyz[rows], shown_white, white)
    grey = grey_balance(profile)

    def statistics(values: np.ndarray) -> dict[str, float]:
        if not len(values):
            return {}
        return {
            "mean": round(float(values.mean()), 3),
            "p95": round(float(np.percentile(values, 95)), 3),
            "max": round(float(values.max()), 3),
            "patches": len(values),
        }

    record = {
        "made": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **provenance,
        "film": layout.film,
        "framebuffer": layout.framebuffer,
        "camera_model": measured.camera_source,
        "colorchecker_fit_delta_e00": {
            "mean": round(measured.colorchecker_fit[0], 3),
            "max": round(measured.colorchecker_fit[1], 3),
        },
        "fitting_delta_e00": statistics(judged["fitting"]),
        "verification_delta_e00": statistics(judged["verification"]),
        "shaper_matrix_delta_e00": statistics(delta_shaper),
        "grey_balance_chroma": {
            "mean": round(float(grey.mean()), 3),
            "max": round(float(grey.max()), 3),
        },
        "flagged_patches": list(measured.flagged),
    }
    if measured.tone is not None:
        record["camera_tone_curve"] = {
            "curve": measured.tone.describe(),
            "grey_row_rms_codes": round(measured.tone.residual, 3),
        }
    profile = replace(profile, extra={"calibration": record})
    return FittedSession(
        profile, measured, judged["fitting"], judged["verification"], delta_shaper, grey
    )


def calibrate_from_photos(
    folder: Path,
    session_file: Path | None = None,
    reference_file: Path | None = None,
    encoding: str = "auto",
    diagnostics: Path | None = None,
) -> FittedSession:
    """``portray calibrate --photos``: the user's photographs measured
    against the session they were shot from."""
    from calibration.layout import load_reference_xyz, load_session

    session_path = session_file or folder / SESSION_FILE
    layout = load_session(session_path)
    reference_path = reference_file or folder / REFERENCE_FILE
    colours = None
    if layout.reference is not None and (reference_file or reference_path.exists()):
        colours = load_reference_xyz(reference_path, len(layout.reference.patches))
    measured = measure_photos(folder, layout, colours, encoding, diagnostics)
    return fit_session(
        layout,
        measured,
        "film-recorder-calibrated",
        {"photos": str(folder), "session": str(session_path), "encoding": encoding},
    )


@dataclass(frozen=True)
class SimulatedPhotos:
    """What the simulator knows of the photographed slides: per target
    patch (layout order, the reference excluded) its true XYZ on the light
    box, and the slide's true white."""

    truth: np.ndarray
    white: np.ndarray


def handheld_camera() -> Camera:
    """The simulated session's camera: on a copy stand, but not quite
    square to the light box, with a little barrel distortion, vignetting
    and sensor noise."""
    from calibration.sim.photo import View

    return Camera(
        view=View(rotation=1.5, tilt=4.0, distortion=-0.02, vignetting=0.15, noise=0.002, seed=7)
    )


def simulate_photos(
    layout: SessionLayout,
    folder: Path,
    camera: Camera | None = None,
    suffix: str = ".tif",
    tone: ToneCurve = SRGB,
    quality: int | None = None,
) -> SimulatedPhotos:
    """Shoots the session's sheets on the simulated recorder and writes
    what a user would bring home: the photographs in order, the session
    file, and the transparency reference's colours (as a
    spectrophotometer would give them). 8-bit photographs are encoded by
    the camera's ``tone`` curve, JPEGs at ``quality``."""
    from calibration.photos import write_photo
    from calibration.sim.camera import photograph_colorchecker
    from calibration.sim.slides import (
        photograph_light_box,
        photograph_slide,
        shoot_sheets,
        true_xyz,
    )

    camera = camera or handheld_camera()
    write = partial(write_photo, tone=tone, quality=quality)

    def shot(number: int) -> Camera:
        # Each exposure's own sensor noise.
        return replace(camera, view=replace(camera.view, seed=camera.view.seed + number))

    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as roll:
        slides = shoot_sheets(layout.pictures(), Path(roll), layout.framebuffer)
    write(folder / f"01-colorchecker{suffix}", photograph_colorchecker(shot(1)))
    write(folder / f"02-light-box{suffix}", photograph_light_box(shot(2)))
    truth: list[np.ndarray] = []
    for number, (sheet, densities) in enumerate(zip(layout.sheets, slides, strict=True)):
        write(
            folder / f"{number + 3:02d}-sheet-{sheet.index + 1}{suffix}",
            photograph_slide(densities, shot(number + 3)),
        )
        xyz = true_xyz(densities)
        truth.append(np.array([xyz[p.y + p.size // 2, p.x + p.size // 2] for p in sheet.patches]))
    save_session(folder / SESSION_FILE, layout)
    if layout.reference is not None:
        save_reference_xyz(folder / REFERENCE_FILE, truth[-1])
        truth = truth[:-1]
    patches = [p for sheet in layout.sheets if sheet is not layout.reference for p in sheet.patches]
    everything = np.vstack(truth)
    white = everything[[i for i, p in enumerate(patches) if p.group == "grid"][-1]]
    return SimulatedPhotos(everything, white)


@dataclass(frozen=True)
class SessionResult:
    """A simulated session: the fit, and the verification colours judged
    against the simulator's truth, calibrated and not, and what the
    camera-based measurement alone contributes."""

    fitted: FittedSession
    verification_codes: np.ndarray
    delta_e_calibrated: np.ndarray
    delta_e_uncalibrated: np.ndarray
    delta_e_camera: np.ndarray
    # The verification colours' true XYZ, relative to the slide's white.
    verification_truth: np.ndarray

    @property
    def profile(self) -> TableProfile:
        return self.fitted.profile


def run_simulated_session(
    start_profile: DeviceProfile,
    verification_codes: np.ndarray,
    camera: Camera | None = None,
    photos: Path | None = None,
    suffix: str = ".tif",
    framebuffer: str = "comtal",
    tone: ToneCurve = SRGB,
    quality: int | None = None,
) -> SessionResult:
    """The whole session on the simulated recorder and camera (the targets
    shown on the simulated ``framebuffer``): the photographs are written
    (into ``photos``, or a temporary folder; 8-bit ones through the
    camera's ``tone`` curve, JPEGs at ``quality``) and measured exactly as
    a user's would be."""
    layout = plan_session(verification_codes, framebuffer=framebuffer)
    with tempfile.TemporaryDirectory() as temporary:
        folder = photos or Path(temporary)
        simulated = simulate_photos(layout, folder, camera, suffix, tone, quality)
        fitted = calibrate_from_photos(folder)
    profile = replace(
        fitted.profile,
        source="portray calibrate (simulated Matrix 3000 and camera)",
        extra={
            "calibration": {
                **fitted.profile.extra["calibration"],
                "photos": str(photos) if photos else "simulated (not kept)",
            }
        },
    )
    fitted = replace(fitted, profile=profile)
    # Judged on the verification colours against the simulator's truth.
    measured = fitted.measurements
    rows = np.array(measured.groups) == "verification"
    truth = simulated.truth[rows]
    results = []
    for candidate in (fitted.profile, start_profile):
        shown, shown_white = profile_predicts(candidate, measured.codes[rows])
        results.append(delta_e(shown, truth, shown_white, simulated.white))
    camera_share = delta_e(
        measured.xyz[rows], truth, measured.group_xyz("grid")[-1], simulated.white
    )
    record = {
        **fitted.profile.extra["calibration"],
        "simulator_truth_delta_e00": {
            "calibrated_mean": round(float(results[0].mean()), 3),
            "calibrated_max": round(float(results[0].max()), 3),
            "uncalibrated_mean": round(float(results[1].mean()), 3),
            "camera_alone_mean": round(float(camera_share.mean()), 3),
        },
    }
    fitted = replace(fitted, profile=replace(fitted.profile, extra={"calibration": record}))
    return SessionResult(
        fitted,
        verification_codes,
        results[0],
        results[1],
        camera_share,
        truth / simulated.white[1],
    )
