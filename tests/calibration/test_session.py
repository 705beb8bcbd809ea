"""The simulated calibration session end to end: camera characterised on
a transparency target, a 9^3 grid shot, photographed and measured, the
table profile built, and judged on ColorChecker colours against the
simulator's ground truth."""

from __future__ import annotations

import numpy as np

from calibration import spectra
from calibration.session import run_simulated_session
from portray.display import load_profile, xyz_to_device_codes


def test_a_simulated_session_calibrates_the_recorder() -> None:
    start = load_profile("film-recorder")
    _, reflectances = spectra.colorchecker()
    wanted = xyz_to_device_codes(
        spectra.xyz_under_light_box(reflectances), start, spectra.light_box_white()
    )
    result = run_simulated_session(start, wanted.astype(int))
    calibrated, uncalibrated = result.delta_e_calibrated, result.delta_e_uncalibrated
    # The accuracy trusted display calibrators recommend, on colours the
    # fit never saw, against the simulator's truth.
    assert calibrated.mean() <= 1.0 and calibrated.max() <= 3.0, (
        calibrated.mean(),
        calibrated.max(),
    )
    assert uncalibrated.mean() > 3 * calibrated.mean()
    assert result.profile.table_size == 11 and not result.profile.placeholder
    assert np.isfinite(calibrated).all()
