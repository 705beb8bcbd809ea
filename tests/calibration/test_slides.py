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


def test_a_transparency_target_of_the_same_film_characterises_the_camera(tmp_path: Path) -> None:
    """Fitted on film colours (a transparency target whose true colours are
    known, as a spectrophotometer would give them), the camera measures
    another slide far better than when fitted on the ColorChecker."""
    from dataclasses import replace

    import colour

    from calibration import spectra
    from calibration.targets import Patch

    random = np.random.default_rng(7)
    base = make_target([])[0]
    reference = replace(
        base,
        patches=tuple(
            Patch(p.x, p.y, p.size, (int(r), int(g), int(b)), "transparency")
            for p, (r, g, b) in zip(
                base.patches, random.integers(0, 256, (len(base.patches), 3)), strict=True
            )
        ),
    )
    measured_sheet = make_target([(120, 80, 60)])[0]
    camera = Camera()
    flat = photograph_light_box(camera)

    def read(sheet, roll: Path) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
        densities = shoot_sheet(sheet.picture(), roll)
        reading = measure_sheet(photograph_slide(densities, camera), sheet, "slide.tif", flat=flat)
        truth = true_xyz(densities)
        xyz = np.array([truth[p.y + p.size // 2, p.x + p.size // 2] for p in sheet.patches])
        return np.array([r.mean for r in reading.patches]) * camera.exposure, xyz

    reference_rgb, reference_xyz_true = read(reference, tmp_path / "reference")
    rgb, truth = read(measured_sheet, tmp_path / "measured")
    white = spectra.light_box_white()
    white_xy = white[:2] / white.sum()
    bright = truth[:, 1] > 0.01
    means = {}
    for name, model in {
        "chart": fit_camera(
            read_colorchecker(photograph_colorchecker(camera), "chart.tif"), reference_xyz()
        ),
        "film": fit_camera(reference_rgb, reference_xyz_true, "root-polynomial-2"),
    }.items():
        delta = colour.delta_E(
            colour.XYZ_to_Lab(model.xyz(rgb), illuminant=white_xy),
            colour.XYZ_to_Lab(truth, illuminant=white_xy),
            method="CIE 2000",
        )
        means[name] = float(delta[bright].mean())
    assert means["film"] < 1.0 < means["chart"], means
