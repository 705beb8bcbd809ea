"""The ColorChecker finder never believes a wrong chart: its colour check
rejects every wrong reading order and every shifted placement, on many
seeded cameras; on seeded synthetic phone photographs (clutter,
perspective, small charts, white pages, screens, decoy grids, quarter
turns, JPEG 70-95, noise, sharpening) every registration is right or
refused; exposure is judged on the chart's patches."""

from __future__ import annotations

import numpy as np
import pytest

from calibration import chart
from calibration.sim.chart_photos import (
    KINDS,
    ChartPhoto,
    chart_colours,
    chart_photo,
    phone_tone,
)
from calibration.tone import srgb_decode

CAMERAS = 300
# The chart's 4 x 6 layout read in each of the 8 ways a square grid can
# be turned or mirrored: the true order first.
LAYOUT = np.arange(24).reshape(4, 6)
READING_ORDERS = {
    "as is": LAYOUT,
    "turned 180": LAYOUT[::-1, ::-1],
    "mirrored left-right": LAYOUT[:, ::-1],
    "mirrored top-bottom": LAYOUT[::-1, :],
    "transposed": LAYOUT.T,
    "turned 90": LAYOUT.T[:, ::-1],
    "turned 270": LAYOUT.T[::-1, :],
    "anti-transposed": LAYOUT.T[::-1, ::-1],
}


def _believed(measured: np.ndarray) -> np.ndarray:
    """The colour checks of :class:`chart.Verdict` on readings ``(n, 24, 3)``."""
    fit = chart.fit_errors(measured)
    grey = np.array([chart.grey_in_order(m) for m in measured])
    result: np.ndarray = (
        (fit.mean(axis=1) <= chart.FIT_MEAN_LIMIT) & (fit.max(axis=1) <= chart.FIT_MAX_LIMIT) & grey
    )
    return result


def _camera_reading(rng: np.random.Generator) -> np.ndarray:
    """The chart as a random phone reads it: a random camera matrix and
    white balance, exposure, a phone's tone curve decoded as sRGB (what
    the reader does with an 8-bit file), and noise."""
    linear = chart_colours(rng) * rng.uniform(0.3, 0.95)
    noisy = linear + rng.normal(0, 0.003, linear.shape)
    result: np.ndarray = srgb_decode(phone_tone(rng, np.clip(noisy, 0, 1)))
    return result


def _surroundings(rng: np.random.Generator, reading: np.ndarray) -> np.ndarray:
    """The 6 x 8 grid of cells around a chart: the chart in the middle,
    its black body and the table's clutter (often the chart's own
    colours, the nastiest decoys) all round."""
    cells = np.empty((chart.GRID_ROWS, chart.GRID_COLUMNS, 3))
    for index in np.ndindex(cells.shape[:2]):
        pick = rng.random()
        if pick < 0.4:
            cells[index] = reading[23] * rng.uniform(0.5, 1.5)
        elif pick < 0.8:
            cells[index] = reading[rng.integers(24)] * rng.uniform(0.8, 1.2)
        else:
            cells[index] = rng.uniform(0.0, 0.9, 3)
    cells[1:5, 1:7] = reading.reshape(4, 6, 3)
    return cells


def test_the_colour_check_rejects_every_wrong_order_and_placement() -> None:
    rng = np.random.default_rng(2024)
    readings = np.stack([_camera_reading(rng) for _ in range(CAMERAS)])
    assert _believed(readings).all(), "a true reading was rejected"
    for name, order in READING_ORDERS.items():
        if name != "as is":
            wrong = _believed(readings[:, order.ravel()])
            assert not wrong.any(), f"{name}: {wrong.sum()} of {CAMERAS} believed"
    placements = [p for p in chart.placements() if p.describe() != "as found"]
    assert len(placements) == 35
    shifted = []
    for reading in readings:
        cells = _surroundings(rng, reading)
        shifted += [cells[p.rows, p.columns] for p in placements]
    wrong = _believed(np.stack(shifted))
    assert not wrong.any(), f"{wrong.sum()} of {len(shifted)} shifted or turned placements believed"


EXPOSURE_CASES = 4


def test_charts_beside_a_white_page_are_not_overexposed() -> None:
    """Seeded photographs with a page (or a screen) beside the chart
    clipped over a fifth of the frame or more: each chart measured."""
    cases = 0
    for seed in range(3000, 3100):
        photo = chart_photo(seed, ("white-page", "screen")[seed % 2], frame=(1200, 900))
        image = _decode(photo)
        if (image.max(axis=2) >= 0.995).mean() < 0.2:
            continue  # the page not bright enough to clip: not this case
        found = _find(photo)
        assert found is not None and _registered_right(found, photo), photo.describe()
        cases += 1
        if cases == EXPOSURE_CASES:
            return
    pytest.fail(f"only {cases} photographs with a fifth of the frame clipped")


def test_clipped_charts_are_overexposed() -> None:
    for seed in range(EXPOSURE_CASES):
        photo = chart_photo(4000 + seed, KINDS[seed], frame=(1200, 900))
        image = np.clip(_decode(photo) * 3.0, 0, 1)
        with pytest.raises(chart.ChartError, match=r"over\.jpg: .*clipped at the white level"):
            chart.find_chart(image, "over.jpg", "srgb")


def _decode(photo: ChartPhoto) -> np.ndarray:
    import cv2

    decoded = cv2.imdecode(np.frombuffer(photo.data, np.uint8), cv2.IMREAD_UNCHANGED)
    assert decoded is not None
    codes = decoded[..., ::-1]
    if codes.dtype == np.uint16:
        return np.ascontiguousarray(codes / 65535.0, dtype=np.float32)
    return np.ascontiguousarray(srgb_decode(codes / 255.0), dtype=np.float32)


def _find(photo: ChartPhoto) -> chart.ChartReading | None:
    encoding = "linear" if photo.suffix == ".tif" else "srgb"
    try:
        return chart.find_chart(_decode(photo), "synthetic", encoding)
    except chart.ChartError:
        return None


def _registered_right(reading: chart.ChartReading, photo: ChartPhoto) -> bool:
    error = np.linalg.norm(reading.centres - photo.centres, axis=1)
    return bool((error < 0.25 * photo.pitch).all())


PHOTOS = 40


def test_synthetic_photographs_are_registered_right_or_refused() -> None:
    found, should, wrong, accepted_bad = 0, 0, [], []
    for seed in range(PHOTOS):
        # Every kind equally often, each seed its own camera and scene.
        photo = chart_photo(1000 + seed, KINDS[seed % len(KINDS)], frame=(1200, 900))
        reading = _find(photo)
        if reading is not None and not _registered_right(reading, photo):
            wrong.append(photo.describe())
        if photo.must_refuse:
            if reading is not None:
                accepted_bad.append(photo.describe())
            continue
        should += 1
        found += reading is not None
    assert not wrong, f"registered wrong: {wrong}"
    assert not accepted_bad, f"accepted though it must be refused: {accepted_bad}"
    # The goal is all; this guards against the finder getting worse.
    assert found >= 0.85 * should, f"found {found} of {should}"
