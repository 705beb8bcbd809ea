"""Characterising the simulated camera from its photograph of a
ColorChecker: the chart is found with cv2.mcc, sampled in the linear
photograph, and the fitted matrix maps camera RGB to XYZ."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.camera_fit import fit_camera, read_colorchecker, reference_xyz
from calibration.geometry import MeasurementError
from calibration.sim.camera import Camera, photograph_colorchecker
from calibration.sim.photo import View
from calibration.spectra import colorchecker


@pytest.mark.parametrize(
    "view",
    [View(), View(rotation=12.0, tilt=15.0, fill=0.6, noise=0.003, vignetting=0.15, seed=2)],
    ids=["square", "tilted-noisy"],
)
def test_the_chart_is_found_and_the_camera_characterised(view: View) -> None:
    camera = Camera(view=view)
    photo = photograph_colorchecker(camera)
    measured = read_colorchecker(photo, "checker.tif")
    _, reflectances = colorchecker()
    truth = camera.raw(reflectances)
    # The patch readings are the camera's own values for each patch.
    falloff = 1.0 - view.vignetting * 0.5  # patches lie well inside the corners
    assert measured == pytest.approx(
        truth, rel=0.2 if view.vignetting else 0.01, abs=0.01 / falloff
    )
    model = fit_camera(measured, reference_xyz())
    # A 3 x 3 camera model is not exact (the sensitivities are not colour
    # matching functions), but close on the chart it was fitted to.
    assert model.fit_mean_delta_e < 2.5, model
    assert model.fit_max_delta_e < 8.0, model


def test_a_photograph_without_the_chart_is_refused() -> None:
    with pytest.raises(MeasurementError, match=r"card.tif: no ColorChecker found"):
        read_colorchecker(np.full((600, 800, 3), 0.4, np.float32), "card.tif")


def test_the_pinned_opencv_has_the_5x_interfaces_used() -> None:
    from importlib.metadata import requires

    import cv2

    # What the installed portray declares (pyproject.toml's pin).
    (pin,) = [d for d in requires("portray") or [] if d.startswith("opencv-contrib")]
    assert pin.endswith(">=5.1,<5.2")
    assert cv2.__version__.startswith("5.1.")
    # 4.x's free functions are gone; these are what calibration calls.
    assert hasattr(cv2.aruco, "ArucoDetector") and not hasattr(cv2.aruco, "detectMarkers")
    assert hasattr(cv2.mcc, "CCheckerDetector_create")
