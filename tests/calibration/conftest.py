"""One simulated calibration session, its photographs kept, shared by the
tests that judge it and the tests that spoil its photographs."""

from __future__ import annotations

from pathlib import Path

import pytest

from calibration.session import SessionResult


@pytest.fixture(scope="session")
def simulated_session(tmp_path_factory: pytest.TempPathFactory) -> tuple[SessionResult, Path]:
    from calibration import spectra
    from calibration.session import run_simulated_session
    from portray.display import load_profile, xyz_to_device_codes

    start = load_profile("film-recorder")
    _, reflectances = spectra.colorchecker()
    wanted = xyz_to_device_codes(
        spectra.xyz_under_light_box(reflectances), start, spectra.light_box_white()
    )
    photos = tmp_path_factory.mktemp("calibration") / "photos"
    return run_simulated_session(start, wanted.astype(int), photos=photos), photos
