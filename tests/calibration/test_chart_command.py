"""`portray calibrate --chart PHOTO [--json] [--diagnostics DIR]`: the
verified ColorChecker's 24 patches, in the chart's order, or one error
line naming the photograph and what failed."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from calibration.photos import write_photo
from calibration.sim.camera import Camera, photograph_colorchecker
from calibration.sim.chart_photos import chart_photo
from calibration.sim.photo import View
from calibration.spectra import colorchecker

if TYPE_CHECKING:
    from conftest import Cli


def test_the_patches_are_printed_as_json_in_the_charts_order(tmp_path: Path, cli: Cli) -> None:
    # Turned half round: the chart's order is not the picture's.
    camera = Camera(view=View(rotation=178.0, tilt=12.0, fill=0.6, noise=0.002, seed=4))
    path = tmp_path / "chart.tif"
    write_photo(path, photograph_colorchecker(camera))
    result = cli("calibrate", "--chart", str(path), "--json")
    assert result.returncode == 0, result.stderr
    printed = json.loads(result.stdout)
    patches = np.array(printed["patches"])
    assert patches.shape == (24, 3)
    _, reflectances = colorchecker()
    assert patches == pytest.approx(camera.raw(reflectances), rel=0.02, abs=0.003)
    assert printed["names"][0] == "dark skin" and printed["names"][23] == "black 2"
    assert printed["fit_delta_e00"]["mean"] < 3


def test_the_table_and_the_diagnostic_picture(tmp_path: Path, cli: Cli) -> None:
    photo = chart_photo(21, "white-page")
    path = tmp_path / f"IMG_0021{photo.suffix}"
    path.write_bytes(photo.data)
    result = cli("calibrate", "--chart", str(path), "--diagnostics", str(tmp_path / "diag"))
    assert result.returncode == 0, result.stderr
    assert f"IMG_0021{photo.suffix}: ColorChecker found and verified" in result.stdout
    assert " 1 dark skin" in result.stdout and "24 black 2" in result.stdout
    assert (tmp_path / "diag" / "IMG_0021-chart.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("make", "message"),
    [
        ("blank", r"blank\.png: no ColorChecker found"),
        ("cut", r"cut\.jpg: the file is damaged or cut short \(premature end"),
        ("cropped", r"cropped\.\w+: part of the chart lies outside the photograph"),
    ],
)
def test_a_bad_photograph_is_one_error_line(
    make: str, message: str, tmp_path: Path, cli: Cli
) -> None:
    import re

    if make == "blank":
        path = tmp_path / "blank.png"
        write_photo(path, np.full((600, 800, 3), 0.4))
    elif make == "cut":
        photo = chart_photo(21, "plain")
        path = tmp_path / "cut.jpg"
        path.write_bytes(photo.data[: len(photo.data) * 8 // 10])
    else:
        photo = chart_photo(2)
        assert photo.kind == "cut-by-frame" and photo.must_refuse
        path = tmp_path / f"cropped{photo.suffix}"
        path.write_bytes(photo.data)
    result = cli("calibrate", "--chart", str(path), "--json")
    assert result.returncode == 1
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("portray: error: "), result.stderr
    assert re.search(message, lines[0]), lines[0]
    assert "no ColorChecker found" not in lines[0] or make == "blank"


def test_options_that_do_not_go_with_chart(tmp_path: Path, cli: Cli) -> None:
    result = cli("calibrate", "--chart", "x.jpg", "-o", str(tmp_path / "p.json"))
    assert result.returncode == 1 and "--output goes with another run" in result.stderr
    result = cli("calibrate", "--json", "-o", str(tmp_path / "p.json"))
    assert result.returncode == 1 and "--json goes with --chart" in result.stderr
    assert not (tmp_path / "p.json").exists()
