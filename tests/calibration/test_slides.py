"""A target shot on the simulated recorder, developed, photographed on the
light box and measured: what the camera-based measurement itself
contributes, against the slide's true colours."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from calibration.camera_fit import fit_camera, read_colorchecker, reference_xyz
from calibration.geometry import measure_sheet
from calibration.sim.camera import Camera, photograph_colorchecker
from calibration.sim.photo import View
from calibration.sim.slides import photograph_light_box, photograph_slide, shoot_sheet, true_xyz
from calibration.targets import make_target


def test_measuring_a_photographed_slide(tmp_path: Path) -> None:
    import colour

    sheet = make_target([(120, 80, 60), (200, 150, 130), (90, 120, 160)])[0]
    densities = shoot_sheet(sheet.picture(), tmp_path / "roll")
    camera = Camera(
        view=View(rotation=4.0, tilt=10.0, fill=0.6, vignetting=0.2, noise=0.002, seed=5)
    )
    model = fit_camera(
        read_colorchecker(photograph_colorchecker(camera), "chart.tif"), reference_xyz()
    )
    reading = measure_sheet(
        photograph_slide(densities, camera), sheet, "slide.tif", flat=photograph_light_box(camera)
    )
    truth = true_xyz(densities)
    expected = np.array(
        [truth[p.y + p.size // 2, p.x + p.size // 2] for p in sheet.patches]
    )  # patches are flat apart from grain
    # The flat field divides out the light box, so readings are relative to
    # it: camera RGB of the bare light box is (0.8, 0.8, 0.8) at this exposure.
    measured = model.xyz(np.array([r.mean for r in reading.patches]) * camera.exposure)
    white = truth.reshape(-1, 3)[np.argmax(truth.reshape(-1, 3)[:, 1])]
    white_xy = white[:2] / white.sum()
    delta = colour.delta_E(
        colour.XYZ_to_Lab(measured, illuminant=white_xy),
        colour.XYZ_to_Lab(expected, illuminant=white_xy),
        method="CIE 2000",
    )
    bright = expected[:, 1] > 0.01  # leave out the darkest patches, where noise rules
    assert np.median(delta[bright]) < 3.0, np.median(delta[bright])
    assert np.percentile(delta[bright], 90) < 6.0
