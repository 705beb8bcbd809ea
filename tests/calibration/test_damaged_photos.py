"""Photographs cut short or corrupted are refused as such, naming the
file: never read as whole (libjpeg fills a cut-short JPEG with grey and
only warns), never reported as "no ColorChecker found", never measured
wrong. Seeded cuts and byte changes of real encoded photographs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from calibration import chart
from calibration.photo_errors import DamagedPhotoError
from calibration.photos import read_photo
from calibration.sim.chart_photos import chart_photo

CUTS = 40
CHANGES = 30


def _encoded(suffix: str) -> tuple[bytes, np.ndarray]:
    """A chart photograph encoded as ``suffix`` and its patch centres."""
    import cv2

    photo = chart_photo(7, "clutter", frame=(1000, 750))
    codes = cv2.imdecode(np.frombuffer(photo.data, np.uint8), cv2.IMREAD_UNCHANGED)
    assert codes is not None
    if suffix == ".tif":
        codes = codes.astype(np.uint16) * 257 if codes.dtype == np.uint8 else codes
    elif codes.dtype == np.uint16:
        codes = np.round(codes / 257).astype(np.uint8)
    parameters = [cv2.IMWRITE_JPEG_QUALITY, 85] if suffix == ".jpg" else []
    ok, buffer = cv2.imencode(suffix, codes, parameters)
    assert ok
    return buffer.tobytes(), photo.centres


@pytest.mark.parametrize("suffix", [".jpg", ".png", ".tif"])
def test_photographs_cut_short_are_refused_by_name(suffix: str, tmp_path: Path) -> None:
    data, _ = _encoded(suffix)
    rng = np.random.default_rng({".jpg": 1, ".png": 2, ".tif": 3}[suffix])
    # The last bytes (a missing end marker) and random places.
    cuts = [len(data) - 1, len(data) - 2, *rng.integers(1, len(data) - 2, CUTS - 2)]
    path = tmp_path / f"IMG_0001{suffix}"
    for cut in cuts:
        path.write_bytes(data[:cut])
        with pytest.raises(DamagedPhotoError, match=rf"IMG_0001{suffix}: the file is damaged"):
            read_photo(path)
        with pytest.raises(DamagedPhotoError, match="damaged or cut short"):
            chart.measure_chart(path)


@pytest.mark.parametrize("suffix", [".jpg", ".png", ".tif"])
def test_changed_bytes_are_refused_or_change_nothing_measured(suffix: str, tmp_path: Path) -> None:
    """A changed byte the decoder notices refuses the file. One it cannot
    notice (in JPEG's entropy-coded data or a TIFF's raw pixels, which
    carry no checksum) changes the picture, and then the chart is either
    registered right or refused by its verification: never misread."""
    data, centres = _encoded(suffix)
    path = tmp_path / f"clean{suffix}"
    path.write_bytes(data)
    clean, _ = read_photo(path)
    rng = np.random.default_rng({".jpg": 11, ".png": 12, ".tif": 13}[suffix])
    outcomes = {"refused": 0, "unchanged": 0, "changed": 0}
    for _ in range(CHANGES):
        changed = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            at = int(rng.integers(0, len(changed)))
            changed[at] = (changed[at] + int(rng.integers(1, 256))) % 256
        path = tmp_path / f"IMG_0002{suffix}"
        path.write_bytes(bytes(changed))
        try:
            pixels, _ = read_photo(path)
        except DamagedPhotoError as error:
            assert str(error).startswith(f"IMG_0002{suffix}: the file is damaged")
            outcomes["refused"] += 1
            continue
        if pixels.shape == clean.shape and np.array_equal(pixels, clean):
            outcomes["unchanged"] += 1
            continue
        outcomes["changed"] += 1
        try:
            reading = chart.measure_chart(path)
        except chart.ChartError:
            continue
        pitch = np.linalg.norm(centres[1] - centres[0])
        assert (np.linalg.norm(reading.centres - centres, axis=1) < 0.25 * pitch).all()
    # PNG's chunks carry CRCs: every change is noticed.
    if suffix == ".png":
        assert outcomes["refused"] == CHANGES, outcomes
    else:
        assert outcomes["refused"] > 0, outcomes
