"""Measuring a session's photographs: the ColorChecker shot characterises
the camera (or, when the transparency reference's colours are known, the
reference slide does, on the film's own dyes), the blank light box is the
flat field, and every sheet's patches are read and turned into XYZ on the
light box. Every problem names the photograph it is in; nothing is fitted
from a set with any photograph missing, misplaced or unmeasurable."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from calibration.camera_fit import CameraModel, fit_camera, reference_xyz
from calibration.chart import ChartError, ChartReading, find_chart
from calibration.geometry import (
    MeasurementError,
    SheetReading,
    check_exposure,
    clipped_patches,
    draw_diagnostics,
    marker_ids,
    measure_sheet,
)
from calibration.layout import SessionLayout
from calibration.photos import code_step, list_photos, read_photo, read_strictly
from calibration.tone import FIT_LIMIT, GREY_PATCHES, SRGB, ToneCurve, estimate_tone_curve

# A sheet with more than this share of its patches flagged is not used.
FLAGGED_LIMIT = 0.05
# The blank light box must be even to this (robust spread / level) in its
# middle: a slide or a chart left in place is not a flat field.
FLAT_UNEVENNESS = 0.05


@dataclass(frozen=True)
class SessionMeasurements:
    """What the photographs say: per patch of the target sheets (the
    reference excluded), in layout order, its code values, set and XYZ on
    the light box (Y = 1 for the bare light box)."""

    camera: CameraModel
    camera_source: str
    # The ColorChecker-fitted 3 x 3 model's own fit (mean, max ΔE00).
    colorchecker_fit: tuple[float, float]
    codes: np.ndarray
    groups: tuple[str, ...]
    xyz: np.ndarray
    flagged: tuple[str, ...]  # "photo: patch (x, y) of set G", for the report
    photos: tuple[Path, ...]
    # Where things were found, for the report's thumbnails: the chart in
    # the first photograph, and every sheet (the reference's too) in the
    # photographs from the third on, in order.
    chart: ChartReading
    sheets: tuple[SheetReading, ...]
    # The tone curve estimated from the chart to make 8-bit photographs'
    # codes linear (None: none was estimated).
    tone: ToneCurve | None = None

    def group_xyz(self, *groups: str) -> np.ndarray:
        keep = np.array([g in groups for g in self.groups], dtype=bool)
        result: np.ndarray = self.xyz[keep]
        return result


def _sheet_of_markers(ids: list[int]) -> str:
    return ", ".join(str(n + 1) for n in sorted({i // 4 for i in ids}))


def _read_without_sheet(
    path: Path, encoding: str, refusal: Callable[[str, str], str], tone: ToneCurve = SRGB
) -> tuple[np.ndarray, str]:
    """A photograph that must show no target sheet (the ColorChecker's,
    the bare light box's) and its encoding; one that shows a sheet is
    refused with ``refusal(name, sheets)``, ``sheets`` the numbers of those
    shown."""
    photo, photo_encoding = read_photo(path, encoding, tone)
    ids = marker_ids(photo)
    if ids:
        raise MeasurementError(refusal(path.name, _sheet_of_markers(ids)))
    return photo, photo_encoding


def _chart_missing(name: str, sheets: str) -> str:
    return (
        f"missing ColorChecker shot: the first photograph, {name}, shows target sheet "
        f"{sheets}; photograph the ColorChecker under the light box's light and name it to "
        "sort first"
    )


def _sheet_for_light_box(name: str, sheets: str) -> str:
    return (
        f"{name}: it shows target sheet {sheets} where the blank light box was expected "
        "(photos in the wrong order?)"
    )


def _expected(layout: SessionLayout) -> str:
    return "; ".join(f"{n}. {what}" for n, what in enumerate(layout.photo_names(), 1))


def measure_photos(
    folder: Path,
    layout: SessionLayout,
    reference_colours: np.ndarray | None = None,
    encoding: str = "auto",
    diagnostics: Path | None = None,
) -> SessionMeasurements:
    """Measures the photographs in ``folder`` (in name order: the
    ColorChecker, the blank light box, then each sheet's slide)."""
    photos = list_photos(folder)
    if not photos:
        raise MeasurementError(
            f"{folder}: no photographs (.tif, .exr, .png, .jpg, or camera RAW such as .dng) "
            "found; expected, in name order: " + _expected(layout)
        )
    # The ColorChecker comes first; a target sheet there means it is missing.
    name = photos[0].name
    chart_photo, chart_encoding = _read_without_sheet(photos[0], encoding, _chart_missing)
    # Found and verified now (exposure judged on its patches), read once
    # the flat field is known.
    chart = _find_chart(chart_photo, name, chart_encoding, diagnostics)
    tone, estimated = SRGB, False
    if chart_encoding == "srgb" and encoding == "auto" and len(photos) > 1:
        # The camera's own curve, from the chart's grey row in codes.
        codes, _ = read_photo(photos[0], "linear")
        tone = _camera_tone(codes, photos[1], chart)
        if tone.residual > FIT_LIMIT:
            raise MeasurementError(
                f"{name}: the ColorChecker's grey row fits no camera tone curve (it misses the "
                f"best by {tone.residual:.1f} codes rms): photograph in RAW or 16-bit linear, or "
                "say --photo-encoding srgb if the camera writes plain sRGB"
            )
        chart_photo, estimated = tone.linear(codes), True
    expected = layout.photo_names()
    if len(photos) != len(expected):
        listed = ", ".join(p.name for p in photos)
        raise MeasurementError(
            f"{folder}: {len(photos)} photographs ({listed}), but the session needs "
            f"{len(expected)}, in name order: {_expected(layout)}"
        )
    # The flat field: the bare light box, lit and even.
    name = photos[1].name
    flat, _ = _read_without_sheet(photos[1], encoding, _sheet_for_light_box, tone)
    check_exposure(flat, name)
    if flat.shape != chart_photo.shape:
        raise MeasurementError(
            f"{name}: {flat.shape[1]}x{flat.shape[0]}, but {photos[0].name} is "
            f"{chart_photo.shape[1]}x{chart_photo.shape[0]}: take every photograph the same way"
        )
    level = _flat_level(flat, name)
    # The chart corrected for the lens's fall-off as the sheets are.
    corrected = np.where(flat > 1e-6, chart_photo / np.maximum(flat, 1e-6), 0.0) * level
    chart_rgb = chart.sample(corrected)
    checker_model = fit_camera(chart_rgb, reference_xyz(), "linear")
    # Every sheet.
    readings: list[SheetReading] = []
    flagged: list[str] = []
    for photo_path, sheet in zip(photos[2:], layout.sheets, strict=True):
        photo, decoded = read_photo(photo_path, encoding, tone)
        check_exposure(photo, photo_path.name, whole_frame=False)
        if photo.shape != flat.shape:
            raise MeasurementError(
                f"{photo_path.name}: {photo.shape[1]}x{photo.shape[0]}, but the blank light box "
                f"{photos[1].name} is {flat.shape[1]}x{flat.shape[0]}: take every photograph "
                "the same way"
            )
        precision = partial(_precision, brightness=float(level.mean()), encoding=decoded, tone=tone)
        reading = measure_sheet(photo, sheet, photo_path.name, flat=flat, precision=precision)
        clipped = clipped_patches(photo, reading)
        if clipped:
            raise MeasurementError(
                f"{photo_path.name}: {clipped} of {len(sheet.patches)} patches are clipped at the "
                "white level: overexposed; photograph it with less exposure"
            )
        if diagnostics is not None:
            diagnostics.mkdir(parents=True, exist_ok=True)
            draw_diagnostics(photo, reading, diagnostics / f"{photo_path.stem}-patches.png")
        bad = [
            f"{photo_path.name}: patch ({patch.x}, {patch.y}) of set {patch.group}"
            for patch, patch_reading in zip(sheet.patches, reading.patches, strict=True)
            if patch_reading.flagged
        ]
        if len(bad) > FLAGGED_LIMIT * len(sheet.patches):
            raise MeasurementError(
                f"{photo_path.name}: {len(bad)} of {len(sheet.patches)} patches are uneven (dust, "
                "glare, blur or a moved camera); photograph it again"
                + ("" if diagnostics else " (--diagnostics DIR draws them)")
            )
        flagged += bad
        readings.append(reading)
    # The camera: on the reference slide's known colours when there are
    # some, else on the ColorChecker.
    reference = layout.reference
    camera, source = checker_model, "the ColorChecker (3 x 3)"
    if reference is not None and reference_colours is not None:
        reference_rgb = np.array([r.mean for r in readings[-1].patches]) * level
        camera = fit_camera(reference_rgb, reference_colours, "thin-plate")
        source = "the transparency reference (thin-plate spline)"
    target = readings[:-1] if reference is not None else readings
    rgb = np.array([r.mean for reading in target for r in reading.patches]) * level
    patches = [p for reading in target for p in reading.sheet.patches]
    return SessionMeasurements(
        camera,
        source,
        (checker_model.fit_mean_delta_e, checker_model.fit_max_delta_e),
        np.array([p.rgb for p in patches], dtype=int),
        tuple(p.group for p in patches),
        camera.xyz(rgb),
        tuple(flagged),
        tuple(photos),
        chart,
        tuple(readings),
        tone if estimated else None,
    )


def _camera_tone(codes: np.ndarray, flat_path: Path, chart: ChartReading) -> ToneCurve:
    """The camera's tone curve from the chart's grey row (``codes``: the
    chart photograph's 8-bit codes in [0, 1]), the greys flat-fielded by
    the blank light box's photograph once a curve can make it linear: the
    lens's fall-off across the row would otherwise pass for a curve."""
    greys = list(GREY_PATCHES)
    tone = estimate_tone_curve(chart.sample(codes)[greys])
    pixels, pixel_type = read_strictly(flat_path)
    flat_codes = pixels[..., :3]
    if pixel_type not in ("uint8", "int8") or flat_codes.shape != codes.shape:
        return tone  # an 8-bit chart with another flat: refused when it is read
    for _ in range(2):
        flat = tone.linear(flat_codes)
        level = _middle(flat)[0]
        if (level <= 0).any():
            return tone
        corrected = tone.linear(codes) / np.maximum(flat, 1e-6) * level
        tone = estimate_tone_curve(tone.encode(chart.sample(corrected)[greys]))
    return tone


def _find_chart(
    photo: np.ndarray, name: str, encoding: str, diagnostics: Path | None
) -> ChartReading:
    """The chart photograph's verified ColorChecker; a photograph with no
    chart at all in it means the chart shot is missing."""
    try:
        return find_chart(photo, name, encoding, diagnostics)
    except ChartError as error:
        if error.found_nothing:
            raise ChartError(f"missing ColorChecker shot: {error}", True) from None
        raise


def _precision(
    ratio: np.ndarray, brightness: float, encoding: str, tone: ToneCurve = SRGB
) -> np.ndarray:
    """Two code steps of the photograph at a flat-fielded level: JPEG's
    blocks wander by a code or two."""
    steps: np.ndarray = 2 * code_step(ratio * brightness, encoding, tone) / brightness
    return steps


def _middle(flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The median camera RGB of the middle tenth of the frame, and its pixels."""
    height, width = flat.shape[:2]
    middle = flat[
        int(height * 0.45) : int(height * 0.55) + 1, int(width * 0.45) : int(width * 0.55) + 1
    ].reshape(-1, 3)
    return np.median(middle, axis=0), middle


def _flat_level(flat: np.ndarray, name: str) -> np.ndarray:
    """The bare light box's camera RGB in the middle of the frame, where
    the lens loses nothing: the scale flat-fielded readings are put back
    into, so that they are camera RGB again."""
    level, middle = _middle(flat)
    spread = 1.4826 * np.median(np.abs(middle - level), axis=0)
    if (level <= 0).any() or (spread > FLAT_UNEVENNESS * level).any():
        raise MeasurementError(
            f"{name}: the middle of the blank light box is not evenly lit (is a slide or the "
            "chart still on it?)"
        )
    result: np.ndarray = level.astype(float)
    return result
