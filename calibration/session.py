"""A calibration session on the simulated rig: a transparency reference
characterises the camera, a grid target is shot and photographed, the
recorder's 3-D table is built from the measurements, and the result is
judged on verification colours against the simulator's ground truth.

Colours are relative to the slide's white (the film at full code on the
light box), the way a profile describes a device.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from calibration.camera_fit import CameraModel, fit_camera
from calibration.geometry import measure_sheet
from calibration.sim.camera import Camera
from calibration.sim.slides import photograph_light_box, photograph_slide, shoot_sheet, true_xyz
from calibration.targets import Sheet, sheets_of
from portray.display import DeviceProfile

GRID_SIDE = 11


def grid_codes(side: int = GRID_SIDE) -> np.ndarray:
    steps = np.round(np.linspace(0, 255, side)).astype(int)
    return np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), -1).reshape(-1, 3)


def coloured_sheets(colours: np.ndarray, group: str, first_sheet: int = 0) -> list[Sheet]:
    """Target sheets holding ``(n, 3)`` code values in order."""
    wanted = [(group, (int(c[0]), int(c[1]), int(c[2]))) for c in colours]
    return sheets_of(wanted, first_sheet)


def _read(sheet: Sheet, camera: Camera, roll: Path) -> tuple[np.ndarray, np.ndarray]:
    """Camera RGB of every patch (flat-fielded, in the light box's scale)
    and the simulator's true XYZ at the patch centres."""
    densities = shoot_sheet(sheet.picture(), roll)
    photo = photograph_slide(densities, camera)
    reading = measure_sheet(
        photo, sheet, f"sheet {sheet.index + 1}", flat=photograph_light_box(camera)
    )
    truth = true_xyz(densities)
    xyz = np.array([truth[p.y + p.size // 2, p.x + p.size // 2] for p in sheet.patches])
    return np.array([r.mean for r in reading.patches]) * camera.exposure, xyz


@dataclass(frozen=True)
class SessionResult:
    profile: DeviceProfile
    camera: CameraModel
    verification_codes: np.ndarray
    delta_e_calibrated: np.ndarray
    delta_e_uncalibrated: np.ndarray
    delta_e_camera: np.ndarray
    # The verification colours' true XYZ, relative to the slide's white.
    verification_truth: np.ndarray
    # The shaper-and-matrix part's ΔE00 on the grid it was fitted to, and
    # the chroma of the calibrated profile's neutrals (grey balance).
    delta_e_fit: np.ndarray
    grey_chroma: np.ndarray


def relative_lab(xyz: np.ndarray, white: np.ndarray) -> np.ndarray:
    from calibration.colour_science import colour as _colour

    colour = _colour()

    white = np.asarray(white, dtype=float)
    result: np.ndarray = colour.XYZ_to_Lab(xyz / white[1], illuminant=white[:2] / white.sum())
    return result


def run_simulated_session(
    start_profile: DeviceProfile, verification_codes: np.ndarray, camera: Camera | None = None
) -> SessionResult:
    """The whole session on the simulated recorder and camera."""
    from calibration.colour_science import colour as _colour

    colour = _colour()

    camera = camera or Camera()
    random = np.random.default_rng(1984)
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        # The camera, characterised on a transparency target of the same film.
        reference = coloured_sheets(random.integers(0, 256, (459, 3)), "transparency", 10)[0]
        reference_rgb, reference_xyz = _read(reference, camera, work / "reference")
        model = fit_camera(reference_rgb, reference_xyz, "thin-plate")
        # The grid and the verification colours.
        wanted = np.vstack([grid_codes(), verification_codes])
        rgb, truth = [], []
        for number, sheet in enumerate(coloured_sheets(wanted, "grid")):
            sheet_rgb, sheet_truth = _read(sheet, camera, work / f"sheet-{number}")
            rgb.append(sheet_rgb)
            truth.append(sheet_truth)
    measured = model.xyz(np.vstack(rgb))
    true = np.vstack(truth)
    grid_count = GRID_SIDE**3
    table = measured[:grid_count]
    white = table[-1]
    values = np.maximum(table / white[1], 0.0)
    # The shaper-and-matrix model gives the profile its primaries, white,
    # curves and black, and the table's inversion its first guess.
    from calibration.fit import fit_shaper_matrix, grey_balance

    shaper, delta_fit = fit_shaper_matrix(grid_codes(), values, knots=GRID_SIDE, evaluations=40)
    profile = replace(
        shaper.to_profile(start_profile, "film-recorder-calibrated"),
        description=(
            "The simulated Matrix 3000 with Kodachrome 25, calibrated by portray's "
            "simulated session."
        ),
        source="calibration.session.run_simulated_session",
        placeholder=False,
        table_size=GRID_SIDE,
        table_xyz=tuple(float(v) for v in values.ravel()),
    )
    # Judged on the verification colours against the simulator's truth.
    true_white = true[grid_count - 1]
    truth_lab = relative_lab(true[grid_count:], true_white)
    codes = verification_codes.astype(np.uint8)

    def predicted_lab(candidate: DeviceProfile) -> np.ndarray:
        from portray.display import device_codes_to_xyz

        xyz = device_codes_to_xyz(codes, candidate, 8, scene_white=None)
        return relative_lab(
            xyz, device_codes_to_xyz(np.full((1, 3), 255, np.uint8), candidate, 8, None)[0]
        )

    calibrated = colour.delta_E(predicted_lab(profile), truth_lab, method="CIE 2000")
    uncalibrated = colour.delta_E(predicted_lab(start_profile), truth_lab, method="CIE 2000")
    camera_share = colour.delta_E(
        relative_lab(measured[grid_count:], white), truth_lab, method="CIE 2000"
    )
    return SessionResult(
        profile,
        model,
        verification_codes,
        calibrated,
        uncalibrated,
        camera_share,
        true[grid_count:] / true_white[1],
        delta_fit,
        grey_balance(profile),
    )
