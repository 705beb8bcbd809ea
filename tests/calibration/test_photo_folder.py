"""A session's photographs that cannot be used: a missing ColorChecker
shot, photographs in the wrong order or missing, cropped, blurred,
overexposed; each refused with the photograph named and the problem said,
and no profile written."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from calibration.geometry import MeasurementError
from calibration.photos import read_photo, write_photo
from calibration.session import SessionResult, calibrate_from_photos

if TYPE_CHECKING:
    from conftest import Cli


def _copy(photos: Path, folder: Path) -> Path:
    shutil.copytree(photos, folder)
    return folder


def _edit(folder: Path, name: str, change: Callable[[np.ndarray], np.ndarray]) -> None:
    pixels, _ = read_photo(folder / name)
    write_photo(folder / name, change(pixels))


def _blur(pixels: np.ndarray) -> np.ndarray:
    import cv2

    blurred: np.ndarray = cv2.GaussianBlur(pixels, (0, 0), 6)
    return blurred


def _swap(folder: Path, first: str, second: str) -> None:
    """Two photographs' names exchanged: shot in the wrong order."""
    (folder / first).rename(folder / "x.tmp")
    (folder / second).rename(folder / first)
    (folder / "x.tmp").rename(folder / second)


def _cut_short(folder: Path, name: str) -> None:
    # A copy interrupted at 80%: libjpeg or libtiff would fill the rest.
    data = (folder / name).read_bytes()
    (folder / name).write_bytes(data[: len(data) * 8 // 10])


def _white_page(pixels: np.ndarray) -> np.ndarray:
    # A white page all round the chart, clipped: half the frame at white.
    paged: np.ndarray = pixels.copy()
    paged[:180] = paged[-180:] = paged[:, :230] = paged[:, -230:] = 1.0
    return paged


def _crop(pixels: np.ndarray) -> np.ndarray:
    # The camera moved: the slide's right part is out of the frame.
    moved = np.zeros_like(pixels)
    moved[:, 520:] = pixels[:, :-520]
    return moved


CASES = {
    "missing-colorchecker": (
        lambda f: (f / "01-colorchecker.tif").unlink(),
        r"missing ColorChecker shot: 02-light-box.tif: no ColorChecker found",
    ),
    "colorchecker-and-light-box-missing": (
        lambda f: [(f / n).unlink() for n in ("01-colorchecker.tif", "02-light-box.tif")],
        r"missing ColorChecker shot: the first photograph, 03-sheet-1.tif, shows target sheet 1",
    ),
    "a-slide-missing": (
        lambda f: (f / "05-sheet-3.tif").unlink(),
        r"6 photographs .* but the session needs 7, in name order: 1. the ColorChecker",
    ),
    "sheets-swapped": (
        lambda f: _swap(f, "03-sheet-1.tif", "04-sheet-2.tif"),
        r"03-sheet-1.tif: it shows sheet 2, not sheet 1: .*wrong order",
    ),
    "slide-where-the-light-box-goes": (
        lambda f: _swap(f, "02-light-box.tif", "03-sheet-1.tif"),
        r"02-light-box.tif: it shows target sheet 1 where the blank light box was expected",
    ),
    "cropped": (
        lambda f: _edit(f, "04-sheet-2.tif", _crop),
        r"04-sheet-2.tif: .*cropped",
    ),
    "blurred": (
        lambda f: _edit(f, "04-sheet-2.tif", _blur),
        r"04-sheet-2.tif: .*out of focus",
    ),
    "overexposed": (
        lambda f: _edit(f, "05-sheet-3.tif", lambda p: np.clip(p * 6, 0, 1)),
        r"05-sheet-3.tif: .*overexposed",
    ),
    "underexposed-colorchecker": (
        lambda f: _edit(f, "01-colorchecker.tif", lambda p: p * 0.05),
        r"01-colorchecker.tif: .*underexposed",
    ),
    "overexposed-colorchecker": (
        lambda f: _edit(f, "01-colorchecker.tif", lambda p: np.clip(p * 3, 0, 1)),
        r"01-colorchecker.tif: ColorChecker patch\(es\) .*19.* clipped .*overexposed",
    ),
    "light-box-cut-short": (
        lambda f: _cut_short(f, "02-light-box.tif"),
        r"02-light-box.tif: the file is damaged or cut short",
    ),
    "colorchecker-cut-short": (
        lambda f: _cut_short(f, "01-colorchecker.tif"),
        r"^01-colorchecker.tif: the file is damaged or cut short",
    ),
    "sheet-cut-short": (
        lambda f: _cut_short(f, "06-sheet-4.tif"),
        r"06-sheet-4.tif: the file is damaged or cut short",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_unusable_photographs_are_refused_by_name(
    case: str, simulated_session: tuple[SessionResult, Path], tmp_path: Path
) -> None:
    spoil, message = CASES[case]
    folder = _copy(simulated_session[1], tmp_path / "photos")
    spoil(folder)
    with pytest.raises(MeasurementError, match=message):
        calibrate_from_photos(folder)


def _bright_surround(pixels: np.ndarray) -> np.ndarray:
    # The bare light box either side of the slide, at white.
    bright: np.ndarray = pixels.copy()
    bright[:, :170] = bright[:, -170:] = 1.0
    return bright


def test_white_beside_the_chart_or_the_slide_is_not_overexposure(
    simulated_session: tuple[SessionResult, Path], tmp_path: Path
) -> None:
    # Exposure is judged on the chart's and the sheet's patches, not on
    # the frame.
    folder = _copy(simulated_session[1], tmp_path / "photos")
    _edit(folder, "01-colorchecker.tif", _white_page)
    _edit(folder, "03-sheet-1.tif", _bright_surround)
    for name, share in (("01-colorchecker.tif", 0.35), ("03-sheet-1.tif", 0.25)):
        pixels, _ = read_photo(folder / name)
        assert (pixels.max(axis=2) >= 0.995).mean() > share
    fitted = calibrate_from_photos(folder)
    expected = simulated_session[0].fitted.measurements.colorchecker_fit
    assert fitted.measurements.colorchecker_fit == pytest.approx(expected, abs=0.05)


def test_the_command_writes_no_profile_from_bad_photographs(
    simulated_session: tuple[SessionResult, Path], tmp_path: Path, cli: Cli
) -> None:
    folder = _copy(simulated_session[1], tmp_path / "photos")
    (folder / "01-colorchecker.tif").unlink()
    profile = tmp_path / "recorder.json"
    result = cli("calibrate", "--photos", str(folder), "-o", str(profile))
    assert result.returncode == 1
    assert "missing ColorChecker shot: 02-light-box.tif" in result.stderr
    assert "Traceback" not in result.stderr
    assert not profile.exists() and not profile.with_suffix(".png").exists()
    (folder / "session.json").unlink()
    result = cli("calibrate", "--photos", str(folder), "-o", str(profile))
    assert result.returncode == 1 and "no session file" in result.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    result = cli(
        "calibrate",
        "--photos",
        str(empty),
        "-o",
        str(profile),
        "--session",
        str(simulated_session[1] / "session.json"),
    )
    assert result.returncode == 1 and "no photographs" in result.stderr
    assert not profile.exists()


def test_the_command_measures_a_photo_folder(
    simulated_session: tuple[SessionResult, Path], tmp_path: Path, cli: Cli
) -> None:
    profile = tmp_path / "recorder.json"
    result = cli(
        "calibrate",
        "--photos",
        str(simulated_session[1]),
        "-o",
        str(profile),
        "--diagnostics",
        str(tmp_path / "diagnostics"),
    )
    assert result.returncode == 0, result.stderr
    assert "camera characterised on the transparency reference" in result.stdout
    assert "verification set (never fitted): ΔE00 mean" in result.stdout
    assert len(list((tmp_path / "diagnostics").glob("*-patches.png"))) == 5
    from portray.display import read_profile

    # The same measurements (to rounding: another process's BLAS threads).
    written = np.array(read_profile(profile).table_xyz)
    assert np.allclose(written, simulated_session[0].profile.table_xyz, rtol=1e-9, atol=1e-12)
