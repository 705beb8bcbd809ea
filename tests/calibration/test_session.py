"""The simulated calibration session end to end: the target slides shot,
photographed and measured from the photo folder as a user's would be, the
camera characterised on the transparency reference, the table profile
built, and judged on ColorChecker colours against the simulator's ground
truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from calibration.layout import load_session
from calibration.session import SessionResult, calibrate_from_photos


def test_a_simulated_session_calibrates_the_recorder(
    simulated_session: tuple[SessionResult, Path],
) -> None:
    result, photos = simulated_session
    calibrated, uncalibrated = result.delta_e_calibrated, result.delta_e_uncalibrated
    # The accuracy trusted display calibrators recommend, on colours the
    # fit never saw, against the simulator's truth.
    assert calibrated.mean() <= 1.0 and calibrated.max() <= 3.0, (
        calibrated.mean(),
        calibrated.max(),
    )
    assert uncalibrated.mean() > 3 * calibrated.mean()
    assert result.delta_e_camera.mean() < calibrated.mean()
    assert result.profile.table_size == 11 and not result.profile.placeholder
    assert np.isfinite(calibrated).all()
    assert result.fitted.measurements.camera_source.startswith("the transparency reference")
    record = result.profile.extra["calibration"]
    assert record["verification_delta_e00"]["patches"] == 24
    assert record["simulator_truth_delta_e00"]["calibrated_mean"] == round(calibrated.mean(), 3)
    assert result.fitted.grey_chroma.mean() < 1.0
    # What a user brings home: the photographs in order and the session.
    names = sorted(p.name for p in photos.iterdir())
    assert names[:3] == ["01-colorchecker.tif", "02-light-box.tif", "03-sheet-1.tif"]
    layout = load_session(photos / "session.json")
    assert len(names) == 2 + len(layout.sheets) + 2  # and session.json, reference-xyz.json
    assert layout.reference is not None and len(layout.codes("grid")) == 11**3


def test_the_photographs_measured_again_give_the_same_profile(
    simulated_session: tuple[SessionResult, Path],
) -> None:
    result, photos = simulated_session
    again = calibrate_from_photos(photos)
    assert again.profile.table_xyz == result.profile.table_xyz
    assert np.array_equal(again.delta_e_verification, result.fitted.delta_e_verification)


def test_without_the_reference_colours_the_colorchecker_characterises_the_camera(
    simulated_session: tuple[SessionResult, Path], tmp_path: Path
) -> None:
    _, photos = simulated_session
    folder = tmp_path / "photos"
    folder.mkdir()
    for path in photos.iterdir():
        if path.name != "reference-xyz.json":
            (folder / path.name).symlink_to(path)
    fitted = calibrate_from_photos(folder)
    assert fitted.measurements.camera_source == "the ColorChecker (3 x 3)"
    # Against its own measurements the profile still fits; the camera's
    # model is what costs accuracy on film dyes (docs/calibration.md).
    assert fitted.delta_e_verification.mean() < 1.5
