"""Camera RAW photographs: DNGs made by the simulator's camera
(:mod:`calibration.sim.dng`) read as linear camera RGB that matches the
16-bit linear TIFF of the same picture; the black and white levels
exactly; saturated photosites caught by every clipping check; a file's
kind taken from its content; damaged RAWs refused in one clean error;
and a RAW through ``portray calibrate --chart``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from calibration.chart import ChartError, find_chart, measure_chart
from calibration.geometry import MeasurementError, check_exposure, clipped_patches, measure_sheet
from calibration.photo_errors import DamagedPhotoError
from calibration.photos import (
    list_photos,
    photo_kind,
    read_photo,
    write_photo,
)
from calibration.sim.camera import Camera, photograph_colorchecker
from calibration.sim.dng import write_dng
from calibration.sim.photo import View, photograph
from calibration.spectra import colorchecker
from calibration.targets import make_target

if TYPE_CHECKING:
    from conftest import Cli

# Small pictures: the chart fills most of a 640 x 480 frame.
CHART_VIEW = View(width=640, height=480, rotation=4.0, tilt=8.0, fill=0.8, noise=0.002, seed=4)
CHECKER = [(115, 82, 68), (194, 150, 130), (98, 122, 157), (87, 108, 67)]


def _both(picture: np.ndarray, folder: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``picture`` written as a 16-bit TIFF and as a DNG, and read back."""
    write_photo(folder / f"{name}.tif", picture)
    write_photo(folder / f"{name}.dng", picture)
    tiff, tiff_encoding = read_photo(folder / f"{name}.tif")
    raw, raw_encoding = read_photo(folder / f"{name}.dng")
    assert tiff_encoding == raw_encoding == "linear"
    return tiff, raw


def _flat(picture: np.ndarray, reach: int = 6, tolerance: float = 1e-3) -> np.ndarray:
    """Where ``picture`` is flat: every channel within ``tolerance`` over a
    window of ``reach`` pixels each way (demosaicing is exact there)."""
    import cv2

    window = np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)
    spread = cv2.dilate(picture, window) - cv2.erode(picture, window)
    flat: np.ndarray = np.all(spread < tolerance, axis=2)
    return flat


def test_a_dng_reads_as_the_linear_tiff_of_the_same_picture(tmp_path: Path) -> None:
    # Without noise, flat areas demosaic exactly: the two readings differ
    # by the 14-bit photosites' and the 16-bit output's rounding alone.
    quiet = Camera(view=View(width=640, height=480, rotation=4.0, tilt=8.0, fill=0.8))
    tiff, raw = _both(photograph_colorchecker(quiet), tmp_path, "quiet")
    assert raw.shape == tiff.shape == (480, 640, 3) and raw.dtype == np.float32
    flat = _flat(tiff)
    assert flat.mean() > 0.5
    assert np.abs(raw - tiff)[flat].max() < 1.5 / 16383
    # With the sensor's noise, the 24 patches measured agree within 0.5%
    # (each pixel's missing colours are interpolated from fewer photosites,
    # which a Bayer sensor has, so their noise averages a little less).
    camera = Camera(view=CHART_VIEW)
    tiff, raw = _both(photograph_colorchecker(camera), tmp_path, "chart")
    from_tiff = find_chart(tiff, "chart.tif").patches
    from_raw = find_chart(raw, "chart.dng").patches
    assert from_raw == pytest.approx(from_tiff, rel=0.005, abs=2e-4)
    _, reflectances = colorchecker()
    assert from_raw == pytest.approx(camera.raw(reflectances), rel=0.02, abs=0.003)


def test_a_sheet_measures_the_same_from_a_dng(tmp_path: Path) -> None:
    sheet = make_target(CHECKER)[0]
    slide = (np.asarray(sheet.picture(), dtype=np.float32) / 255.0) ** 2.2 * 0.8
    view = View(rotation=7.0, tilt=10.0, fill=0.6, vignetting=0.15, noise=0.002, seed=5)
    tiff, raw = _both(photograph(slide, view), tmp_path, "sheet")
    flat_tiff, flat_raw = _both(photograph(np.full_like(slide, 0.8), view), tmp_path, "flat")
    from_tiff = measure_sheet(tiff, sheet, "sheet.tif", flat=flat_tiff)
    from_raw = measure_sheet(raw, sheet, "sheet.dng", flat=flat_raw)
    means_tiff = np.array([p.mean for p in from_tiff.patches])
    means_raw = np.array([p.mean for p in from_raw.patches])
    # Flat-fielded ratios: within 1% and one thousandth of white in the
    # dark, where the photosites' own noise dominates.
    assert np.abs(means_raw - means_tiff).max() < 0.01 * means_tiff.max() + 1e-3
    assert np.median(np.abs(means_raw - means_tiff) / means_tiff) < 0.005
    assert sum(p.flagged for p in from_raw.patches) <= 3


@pytest.mark.parametrize(("black", "white"), [(512, 16383), (2048, 15000), (0, 4095)])
def test_black_and_white_levels_scale_exactly(black: int, white: int, tmp_path: Path) -> None:
    """A photosite value v reads back as (v - black) / (white - black) in a
    flat area, bright ones included: LibRaw's default would take a picture
    whose brightest value is above 75% of white as white there."""
    codes = np.array([black, black + 1, black + 37, (black + white) // 2, white - 300, white - 1])
    values = (codes - black) / (white - black)
    picture = np.zeros((48, 32 * len(codes), 3))
    for index, value in enumerate(values):
        picture[:, 32 * index : 32 * (index + 1)] = value
    path = tmp_path / "levels.dng"
    write_dng(path, picture, black=black, white=white)
    pixels, encoding = read_photo(path)
    assert encoding == "linear"
    for index, value in enumerate(values):
        area = pixels[16:32, 32 * index + 8 : 32 * index + 24]
        # Half of the 16-bit output's step, and nothing else; black is 0.
        assert np.abs(area - value).max() <= 0.5 / 65535 + 1e-7, (codes[index], area.max())
        assert value > 0 or (area == 0).all()
    assert (pixels < 1.0).all()


def test_saturated_photosites_read_at_white_in_every_channel(tmp_path: Path) -> None:
    # Green alone beyond white: a TIFF's average over the channels stays
    # below the clipping check's level; the RAW's saturated photosites
    # mark their pixels white in every channel, and the check refuses it.
    light_box = np.full((300, 400, 3), [0.7, 1.3, 0.6])
    tiff, raw = _both(light_box, tmp_path, "light-box")
    check_exposure(tiff, "light-box.tif")
    assert (raw == 1.0).all()
    with pytest.raises(MeasurementError, match=r"light-box\.dng: 100% of the photograph .* over"):
        check_exposure(raw, "light-box.dng")
    # Turned as the camera was held: the mark follows the picture.
    picture = np.full((120, 160, 3), [0.3, 0.5, 0.2])
    picture[10:30, 100:140, 0] = 1.2  # red alone beyond white
    for orientation in (1, 3, 6, 8):
        path = tmp_path / f"turned-{orientation}.dng"
        write_dng(path, picture, orientation)
        pixels, _ = read_photo(path)
        white = (pixels == 1.0).all(axis=2)
        assert white[10:30, 100:140].all() and white.sum() < 2 * 20 * 40, orientation
        assert np.abs(pixels[60:, :80] - [0.3, 0.5, 0.2]).max() < 1e-3


def test_an_overexposed_raw_is_refused_by_the_clipping_checks(tmp_path: Path) -> None:
    sheet = make_target(CHECKER)[0]
    slide = (np.asarray(sheet.picture(), dtype=np.float32) / 255.0) ** 2.2
    view = View(rotation=3.0, fill=0.6, noise=0.002, seed=6)
    path = tmp_path / "bright.dng"
    write_photo(path, photograph(slide * 1.6, view))
    photo, _ = read_photo(path)
    reading = measure_sheet(photo, sheet, path.name)
    assert clipped_patches(photo, reading) > 20
    # The chart: its light patches clipped, refused as clipped.
    path = tmp_path / "bright-chart.dng"
    write_photo(path, photograph_colorchecker(Camera(exposure=1.5, view=CHART_VIEW)))
    with pytest.raises(ChartError, match=r"bright-chart\.dng: .*clipped at the white level"):
        measure_chart(path)


def test_a_photograph_is_read_as_what_it_holds_whatever_its_name(tmp_path: Path) -> None:
    picture = photograph_colorchecker(Camera(view=View(width=160, height=120, fill=0.9)))
    names = {"jpeg": "shot.jpg", "png": "shot.png", "tiff": "shot.tif", "raw": "shot.dng"}
    truth = {}
    for kind, name in names.items():
        write_photo(tmp_path / name, picture)
        truth[kind] = read_photo(tmp_path / name)
    assert [truth[k][1] for k in names] == ["srgb", "srgb", "linear", "linear"]
    for kind, name in names.items():
        for other in (".jpg", ".tif", ".dng", ".png"):
            wrong = tmp_path / f"mislabelled-{kind}{other}"
            shutil.copy(tmp_path / name, wrong)
            assert photo_kind(wrong.read_bytes(), other) == kind
            pixels, encoding = read_photo(wrong)
            assert encoding == truth[kind][1] and np.array_equal(pixels, truth[kind][0])
    # A cut-short DNG named .jpg is judged as the RAW it is.
    data = (tmp_path / "shot.dng").read_bytes()
    (tmp_path / "cut.jpg").write_bytes(data[: len(data) // 2])
    with pytest.raises(
        DamagedPhotoError, match=r"cut\.jpg: the file is damaged or cut short \(premature end"
    ):
        read_photo(tmp_path / "cut.jpg")


def test_the_makers_raws_are_known_by_their_first_bytes() -> None:
    tiff = b"II*\x00\x08\x00\x00\x00\x00\x00\x00\x00\x00\x00"
    starts = {
        b"II*\x00\x10\x00\x00\x00CR\x02\x00": "raw",  # Canon CR2
        b"\x00\x00\x00\x18ftypcrx \x00\x00\x00\x01": "raw",  # Canon CR3
        b"FUJIFILMCCD-RAW 0201FF383501": "raw",  # Fujifilm RAF
        b"IIRO\x08\x00\x00\x00": "raw",  # Olympus ORF
        b"IIRS\x08\x00\x00\x00": "raw",
        b"MMOR\x00\x00\x00\x08": "raw",
        b"IIU\x00\x08\x00\x00\x00": "raw",  # Panasonic RW2
        tiff: "tiff",  # a TIFF with no directory entries: no RAW
        b"\x76\x2f\x31\x01\x02\x00\x00\x00": "exr",
        b"\x89PNG\r\n\x1a\n": "png",
        b"\xff\xd8\xff\xdb": "jpeg",
    }
    for start, kind in starts.items():
        assert photo_kind(start, ".jpg") == kind, start
    # Bytes that say nothing: the name decides.
    assert [photo_kind(b"", s) for s in (".NEF", ".Arw", ".tif", ".jpeg", ".xyz")] == [
        "raw",
        "raw",
        "tiff",
        "jpeg",
        "",
    ]


def test_raw_suffixes_are_listed_in_any_case(tmp_path: Path) -> None:
    names = ["IMG_10.CR2", "IMG_9.nef", "DSC_1.ARW", "a.Raf", "b.orf", "c.RW2", "d.cr3", "e.dng"]
    for name in [*names, "notes.txt", "f.xmp"]:
        (tmp_path / name).write_bytes(b"")
    listed = [p.name for p in list_photos(tmp_path)]
    assert sorted(listed) == sorted(names)
    assert listed.index("IMG_9.nef") < listed.index("IMG_10.CR2")


def test_a_raw_is_linear_whatever_the_encoding_says(tmp_path: Path) -> None:
    path = tmp_path / "grey.dng"
    write_dng(path, np.full((32, 48, 3), 0.25))
    for encoding in ("auto", "linear"):
        pixels, decoded = read_photo(path, encoding)
        assert decoded == "linear" and np.abs(pixels - 0.25).max() < 1e-4
    with pytest.raises(MeasurementError, match=r"grey\.dng: a RAW photograph is linear camera"):
        read_photo(path, "srgb")


DAMAGES = 60


def test_damaged_raws_are_one_clean_error(tmp_path: Path) -> None:
    """Seeded cuts anywhere (refused as cut short, naming the file) and
    changed bytes, mostly in the header and directories (refused, or read
    as a picture: never a crash or LibRaw's own words on the terminal).
    LibRaw is given only files whose directories and the data they point
    to lie inside the file; what it would only print is a refusal too."""
    camera = Camera(view=View(width=320, height=240, fill=0.9, noise=0.002, seed=8))
    path = tmp_path / "clean.dng"
    write_photo(path, photograph_colorchecker(camera))
    data = path.read_bytes()
    rng = np.random.default_rng(24)
    damaged = tmp_path / "IMG_0003.dng"
    cuts = [0, 3, 7, 100, len(data) - 1, *rng.integers(8, len(data) - 1, DAMAGES - 5)]
    for cut in cuts:
        damaged.write_bytes(data[:cut])
        with pytest.raises(DamagedPhotoError, match=r"^IMG_0003\.dng: the file is damaged or cut"):
            read_photo(damaged)
    outcomes = {"refused": 0, "read": 0}
    for _ in range(DAMAGES):
        changed = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            at = int(rng.integers(0, 1024 if rng.random() < 0.8 else len(changed)))
            changed[at] = (changed[at] + int(rng.integers(1, 256))) % 256
        damaged.write_bytes(bytes(changed))
        try:
            read_photo(damaged)
        except MeasurementError as error:
            assert str(error).startswith("IMG_0003.dng: ") and "\n" not in str(error)
            outcomes["refused"] += 1
        else:
            outcomes["read"] += 1
    assert outcomes["refused"] > 0, outcomes


def test_libraw_waits_until_a_raw_is_read(tmp_path: Path) -> None:
    write_photo(tmp_path / "a.tif", np.full((30, 40, 3), 0.5))
    code = (
        "import sys; from pathlib import Path; from calibration.photos import read_photo; "
        f"read_photo(Path({str(tmp_path / 'a.tif')!r})); print('rawpy' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-I", "-c", code], capture_output=True, text=True)
    assert result.stdout.strip() == "False", result.stderr


def test_a_raw_through_calibrate_chart(tmp_path: Path, cli: Cli) -> None:
    camera = Camera(view=View(rotation=178.0, tilt=12.0, fill=0.6, noise=0.002, seed=4))
    path = tmp_path / "IMG_0001.dng"
    write_dng(path, photograph_colorchecker(camera), orientation=6)
    result = cli("calibrate", "--chart", str(path), "--json")
    assert result.returncode == 0, result.stderr
    patches = np.array(json.loads(result.stdout)["patches"])
    _, reflectances = colorchecker()
    assert patches == pytest.approx(camera.raw(reflectances), rel=0.02, abs=0.003)
    # Said to be sRGB, or cut short: one error line each.
    result = cli("calibrate", "--chart", str(path), "--photo-encoding", "srgb")
    assert result.returncode == 1 and result.stdout == ""
    assert result.stderr.strip().splitlines() == [
        "portray: error: IMG_0001.dng: a RAW photograph is linear camera data, not "
        "sRGB-encoded; leave --photo-encoding at auto (or say linear)"
    ]
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 8 // 10])
    result = cli("calibrate", "--chart", str(path))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 1 and len(lines) == 1, result.stderr
    assert lines[0].startswith("portray: error: IMG_0001.dng: the file is damaged or cut short")
