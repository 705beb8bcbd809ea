"""Targets and their measurement in photographs: detection and patch
readings under perspective, rotation, lens distortion, vignetting and
noise, and clear refusals of photographs that cannot be measured."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from calibration.geometry import MeasurementError, check_exposure, draw_diagnostics, measure_sheet
from calibration.sim.photo import View, photograph
from calibration.targets import load_layout, make_target, patch_sets, save_layout

CHECKER = [(115, 82, 68), (194, 150, 130), (98, 122, 157), (87, 108, 67)]


def linear(codes: np.ndarray) -> np.ndarray:
    return (np.asarray(codes, dtype=np.float32) / 255.0) ** 2.2


def test_target_holds_every_patch_set_once(tmp_path: Path) -> None:
    sheets = make_target(CHECKER)
    patches = [p for sheet in sheets for p in sheet.patches]
    groups = {p.group for p in patches}
    assert groups == {
        "ramp-red",
        "ramp-green",
        "ramp-blue",
        "neutral",
        "primaries",
        "spread",
        "verification",
    }
    assert sum(p.group == "ramp-red" for p in patches) == 17
    assert sum(p.group == "spread" for p in patches) == 300
    assert len(patches) == len(patch_sets()) + len(CHECKER)
    picture = sheets[0].picture()
    for patch in sheets[0].patches:
        block = picture[patch.y : patch.y + patch.size, patch.x : patch.x + patch.size]
        assert np.all(block == patch.rgb)
    # Patches keep gaps and stay clear of the markers.
    boxes = [(p.x, p.y, p.x + p.size, p.y + p.size) for p in sheets[0].patches]
    for marker in sheets[0].markers:
        (x0, y0), (x1, y1) = marker.corners[0], marker.corners[2]
        assert not any(
            a < x1 + 4 and c > x0 - 4 and b < y1 + 4 and d > y0 - 4 for a, b, c, d in boxes
        )
    save_layout(tmp_path / "target.json", sheets)
    assert load_layout(tmp_path / "target.json") == sheets


@pytest.mark.parametrize(
    "view",
    [
        View(),
        View(rotation=17.0, tilt=20.0, fill=0.55),
        View(rotation=-90.0, tilt=-25.0, fill=0.6),
        View(rotation=183.0, distortion=-0.04, vignetting=0.3, noise=0.01, seed=3),
    ],
    ids=["square", "turned-tilted", "quarter-turn", "distorted-vignetted-noisy"],
)
def test_patches_are_read_under_perspective_rotation_and_noise(view: View, tmp_path: Path) -> None:
    sheet = make_target(CHECKER)[0]
    slide = linear(sheet.picture())
    photo = photograph(slide, view)
    flat = photograph(np.ones_like(slide), View(**{**view.__dict__, "noise": 0.0}))
    reading = measure_sheet(photo, sheet, "photo.exr", flat=flat if view.vignetting else None)
    assert reading.markers_found == (0, 1, 2, 3)
    truth = np.array([linear(np.array(p.rgb)) for p in sheet.patches])
    measured = np.array([r.mean for r in reading.patches])
    error = np.abs(measured - truth)
    # Lens distortion is not modelled by the homography: the sampled centre
    # region keeps its readings clean anyway.
    assert np.percentile(error, 99) < 0.02, np.percentile(error, 99)
    assert sum(r.flagged for r in reading.patches) <= 3
    draw_diagnostics(photo, reading, tmp_path / "found.png")
    assert (tmp_path / "found.png").stat().st_size > 0


def test_unmeasurable_photographs_are_refused() -> None:
    sheets = make_target(CHECKER)
    sheet = sheets[0]
    slide = linear(sheet.picture())
    with pytest.raises(MeasurementError, match=r"blank.exr: no target markers found: no target"):
        measure_sheet(np.full((600, 800, 3), 0.5, np.float32), sheet, "blank.exr")
    with pytest.raises(MeasurementError, match=r"black.exr: .* far too dark"):
        measure_sheet(np.zeros((600, 800, 3), np.float32), sheet, "black.exr")
    with pytest.raises(MeasurementError, match=r"dark.exr: .*underexposed"):
        check_exposure(photograph(slide, View()) * 0.02, "dark.exr")
    # Most of the target outside the frame: one marker is left.
    cropped = photograph(slide, View(fill=0.9, shift=(0.42, 0.3)))
    with pytest.raises(MeasurementError, match=r"crop.exr: .*cropped"):
        measure_sheet(cropped, sheet, "crop.exr")
    # Another sheet's markers: photographs in the wrong order.
    from dataclasses import replace

    other = replace(sheet, index=1, markers=make_target(CHECKER * 200)[1].markers)
    with pytest.raises(MeasurementError, match="another sheet"):
        measure_sheet(photograph(slide, View()), other, "order.exr")
    # Blurred past recognition.
    import cv2

    blurred = cv2.GaussianBlur(photograph(slide, View()), (0, 0), 12)
    with pytest.raises(MeasurementError, match=r"blur.exr: no target markers.*out of focus"):
        measure_sheet(blurred, sheet, "blur.exr")
    # Just past what detection survives: a marker or none is found.
    for sigma in (2.0, 2.5):
        with pytest.raises(MeasurementError, match=r"soft.exr: .*out of focus"):
            measure_sheet(
                photograph(slide, View(blur=sigma, tilt=20, noise=0.005)), sheet, "soft.exr"
            )
    # A slightly soft photograph is still measured.
    measure_sheet(photograph(slide, View(blur=1.0, tilt=20, noise=0.005)), sheet, "fine.exr")
    with pytest.raises(MeasurementError, match=r"over.exr: .*overexposed"):
        check_exposure(np.clip(photograph(slide, View()) * 8, 0, 1), "over.exr")


def test_a_speck_on_a_patch_is_flagged() -> None:
    sheet = make_target(CHECKER)[0]
    slide = linear(sheet.picture())
    patch = sheet.patches[40]
    slide[patch.y + 7 : patch.y + 10, patch.x + 7 : patch.x + 10] = 1.0  # dust catching the light
    reading = measure_sheet(photograph(slide, View(noise=0.002)), sheet, "dust.exr")
    flagged = [index for index, r in enumerate(reading.patches) if r.flagged]
    assert 40 in flagged and len(flagged) <= 2


@pytest.mark.parametrize("suffix", [".jpg", ".png"])
def test_an_eight_bit_camera_rendering_is_measured(suffix: str, tmp_path: Path) -> None:
    from functools import partial

    from calibration.measure import _precision
    from calibration.photos import read_photo, write_photo

    sheet = make_target(CHECKER)[0]
    slide = linear(sheet.picture())
    view = View(rotation=12.0, tilt=15.0, fill=0.55, vignetting=0.2)
    write_photo(tmp_path / f"slide{suffix}", photograph(slide * 0.8, view))
    write_photo(tmp_path / f"flat{suffix}", photograph(np.full_like(slide, 0.8), view))
    photo, encoding = read_photo(tmp_path / f"slide{suffix}")
    flat, _ = read_photo(tmp_path / f"flat{suffix}")
    assert encoding == "srgb"
    precision = partial(_precision, brightness=0.8, encoding=encoding)
    reading = measure_sheet(photo, sheet, "slide", flat=flat, precision=precision)
    truth = np.array([linear(np.array(p.rgb)) for p in sheet.patches])
    measured = np.array([r.mean for r in reading.patches])
    assert np.percentile(np.abs(measured - truth), 99) < 0.02
    # Code steps and JPEG's blocks are not unevenness.
    assert sum(r.flagged for r in reading.patches) <= 3
