"""The calibration report (calibration/report.py): the picture and the HTML
page land together or not at all, and say what they must: every
verification patch with its ΔE00, the figures in words, the flagged
patches, a thumbnail per photograph; and ``calibrate --photos -o p.json``
writes p.json, p.png and p.html."""

from __future__ import annotations

import base64
import os
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from calibration.chart import patch_names
from calibration.photos import read_photo
from calibration.report import (
    MEASUREMENTS,
    ReportData,
    Thumbnail,
    html_path,
    session_report,
    verification_delta_e,
    write_report,
)
from calibration.report_data import delta_e_text
from calibration.report_picture import THUMB_WIDTH, _small, layout
from calibration.session import SessionResult
from portray.atomic import WriteError, atomic_group
from portray.imageio import read_image

if TYPE_CHECKING:
    from conftest import Cli

# Tags HTML writes without an end tag; in the SVG, rect and line close
# themselves or hold a title.
VOID = {"meta", "img", "br", "line"}


def synthetic(flagged: int = 3, uncalibrated: bool = True) -> ReportData:
    """A report of 24 named patches and three photographs of odd sizes."""
    rng = np.random.default_rng(24)
    names = tuple(f"{n} {name}" for n, name in enumerate(patch_names(), 1))
    shapes = [(90, 120, 3), (40, 40, 3)]
    thumbnails = [
        Thumbnail(f"0{n}-photo.tif", f"what photograph {n} shows", rng.integers(0, 256, shape))
        for n, shape in enumerate(shapes, 1)
    ]
    thumbnails.append(Thumbnail("03-sheet.tif", "a sheet", np.full((214, THUMB_WIDTH, 3), 90)))
    return ReportData(
        title="recorder",
        subject="the 24 ColorChecker colours",
        judged_against=MEASUREMENTS,
        names=names,
        target=rng.integers(0, 256, (24, 3), dtype=np.uint8),
        result=rng.integers(0, 256, (24, 3), dtype=np.uint8),
        calibrated=rng.uniform(0, 3, 24),
        uncalibrated=rng.uniform(2, 20, 24) if uncalibrated else None,
        flagged=tuple(f"05-sheet-3.tif: patch ({x}, 60) of set grid" for x in range(flagged)),
        thumbnails=tuple(
            replace(thumbnail, picture=thumbnail.picture.astype(np.uint8))
            for thumbnail in thumbnails
        ),
    )


class Page(HTMLParser):
    """The page's text, its images, and whether every tag closes in order."""

    def __init__(self) -> None:
        super().__init__()
        self.open: list[str] = []
        self.problems: list[str] = []
        self.text: list[str] = []
        self.images: list[dict[str, str | None]] = []
        self.svgs = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "img":
            self.images.append(dict(attrs))
        if tag == "svg":
            self.svgs += 1
        if tag not in VOID:
            self.open.append(tag)

    def handle_startendtag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        pass

    def handle_endtag(self, tag: str) -> None:
        if not self.open or self.open[-1] != tag:
            self.problems.append(f"</{tag}> closes {self.open[-1:] or 'nothing'}")
        else:
            self.open.pop()

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def parse(page: str) -> Page:
    parser = Page()
    parser.feed(page)
    parser.close()
    assert parser.problems == [] and parser.open == [], (parser.problems, parser.open)
    return parser


def test_the_picture_and_the_page_land_together(tmp_path: Path) -> None:
    data = synthetic()
    write_report(tmp_path / "p.png", data)
    assert sorted(os.listdir(tmp_path)) == ["p.html", "p.png"]
    assert html_path(tmp_path / "p.png") == tmp_path / "p.html"
    with atomic_group() as files:
        write_report(tmp_path / "q.png", data, files)
        assert not (tmp_path / "q.png").exists(), "committed with the group, not before"
    assert (tmp_path / "q.png").exists() and (tmp_path / "q.html").exists()


def test_nothing_lands_when_a_write_fails(tmp_path: Path) -> None:
    # The page cannot be written (a folder holds its name): no picture either.
    (tmp_path / "p.html").mkdir()
    with pytest.raises(WriteError, match=r"p\.html"):
        write_report(tmp_path / "p.png", synthetic())
    assert os.listdir(tmp_path) == ["p.html"]
    # The picture cannot be written: no page, and the profile of the same
    # group is not written either.
    (tmp_path / "q.png").mkdir()
    with pytest.raises(WriteError, match=r"q\.png"), atomic_group() as files:
        files.write_text(tmp_path / "q.json", "{}")
        write_report(tmp_path / "q.png", synthetic(), files)
    assert sorted(os.listdir(tmp_path)) == ["p.html", "q.png"]


# calibrate's own write block (calibration/cli.py), the report of a small
# synthetic session with the shipped starting profile, under a file-size
# limit (RLIMIT_FSIZE) given in bytes (-1: none).
CALIBRATE_WRITE = """
import resource, sys
from pathlib import Path
import numpy as np
from calibration.report import MEASUREMENTS, ReportData, Thumbnail, write_report
from portray.atomic import WriteError, atomic_group
from portray.display import load_profile, write_profile

folder, limit = Path(sys.argv[1]), int(sys.argv[2])
rng = np.random.default_rng(5)
data = ReportData(
    title="film-recorder",
    subject="24 colours",
    judged_against=MEASUREMENTS,
    names=tuple(f"patch {n}" for n in range(1, 25)),
    target=rng.integers(0, 256, (24, 3)).astype(np.uint8),
    result=rng.integers(0, 256, (24, 3)).astype(np.uint8),
    calibrated=rng.uniform(0, 3, 24),
    uncalibrated=rng.uniform(2, 20, 24),
    thumbnails=(Thumbnail("01.tif", "a photograph", rng.integers(0, 256, (90, 120, 3), np.uint8)),),
)
if limit >= 0:
    hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
try:
    with atomic_group() as files:
        write_report(folder / "p.png", data, files)
        write_profile(folder / "p.json", load_profile("film-recorder"), files)
except WriteError as error:
    print(error)
"""


def test_the_profile_and_its_report_land_together_under_any_size_limit(tmp_path: Path) -> None:
    """The profile, the picture and the page under file-size limits around
    and between their sizes: all three or none, never a report alone."""
    import errno
    import random
    import subprocess
    import sys

    def write(folder: Path, limit: int) -> str:
        folder.mkdir()
        result = subprocess.run(
            [sys.executable, "-B", "-I", "-c", CALIBRATE_WRITE, str(folder), str(limit)],
            capture_output=True,
            text=True,
            check=False,
        )
        assert result.returncode == 0 and result.stderr == "", result.stderr
        return result.stdout.strip()

    assert write(tmp_path / "reference", -1) == ""
    reference = {p.name: p.read_bytes() for p in (tmp_path / "reference").iterdir()}
    assert sorted(reference) == ["p.html", "p.json", "p.png"]
    sizes = sorted(len(data) for data in reference.values())
    limits = [0, sizes[-1] - 1, sizes[-1], sizes[-1] + 1]
    limits += [size + offset for size in sizes[:-1] for offset in (-1, 0, 1)]
    limits += [random.Random(11).randint(sizes[0], sizes[-1] - 1) for _ in range(2)]
    for number, limit in enumerate(limits):
        folder = tmp_path / f"case-{number}"
        message = write(folder, limit)
        if limit >= sizes[-1]:
            written = {p.name: p.read_bytes() for p in folder.iterdir()}
            assert message == "" and written == reference, limit
        else:
            assert message.endswith(f"cannot write: {os.strerror(errno.EFBIG)}"), (limit, message)
            assert os.listdir(folder) == [], (limit, os.listdir(folder))


def test_the_page_names_every_patch_with_its_delta_e(tmp_path: Path) -> None:
    data = synthetic()
    write_report(tmp_path / "p.png", data)
    page = parse((tmp_path / "p.html").read_text(encoding="utf-8"))
    text = " ".join(page.text)
    for name, value in zip(data.names, data.calibrated, strict=True):
        assert f"{name}: ΔE00 {delta_e_text(float(value))}" in text
    assert page.svgs == 1
    # Everything in the one file: no scripts, nothing fetched.
    source = (tmp_path / "p.html").read_text(encoding="utf-8")
    assert "<script" not in source and "http://" not in source.replace(
        'xmlns="http://www.w3.org/2000/svg"', ""
    )
    assert "https://" not in source


@pytest.mark.parametrize("uncalibrated", [True, False])
def test_the_figures_in_words_match_the_numbers(tmp_path: Path, uncalibrated: bool) -> None:
    data = synthetic(uncalibrated=uncalibrated)
    write_report(tmp_path / "p.png", data)
    text = " ".join(parse((tmp_path / "p.html").read_text(encoding="utf-8")).text)
    series = [("Calibrated profile", data.calibrated)]
    if data.uncalibrated is not None:
        series.append(("Uncalibrated (the starting profile)", data.uncalibrated))
    for label, values in series:
        mean, p95, top = values.mean(), np.percentile(values, 95), values.max()
        assert (
            f"{label}: ΔE00 mean {mean:.2f}, 95th percentile {p95:.2f}, max {top:.2f} "
            "(24 patches)." in text
        )
    assert ("Uncalibrated" in text) == uncalibrated
    assert f"judged against {MEASUREMENTS}" in text


def test_flagged_patches_are_listed(tmp_path: Path) -> None:
    for count in (0, 3):
        data = synthetic(flagged=count)
        write_report(tmp_path / f"p{count}.png", data)
        text = " ".join(parse((tmp_path / f"p{count}.html").read_text(encoding="utf-8")).text)
        for flagged in data.flagged:
            assert flagged in text
        assert ("None: every patch was even." in text) == (count == 0)
        assert (f"{count} uneven patch(es)" in text) == (count > 0)


def test_a_thumbnail_per_photograph(tmp_path: Path) -> None:
    import cv2

    data = synthetic()
    write_report(tmp_path / "p.png", data)
    page = parse((tmp_path / "p.html").read_text(encoding="utf-8"))
    assert len(page.images) == len(data.thumbnails)
    for image, thumbnail in zip(page.images, data.thumbnails, strict=True):
        source = str(image["src"])
        assert source.startswith("data:image/png;base64,")
        encoded = np.frombuffer(base64.b64decode(source.split(",", 1)[1]), np.uint8)
        decoded = cv2.imdecode(encoded, cv2.IMREAD_COLOR)
        assert decoded is not None and np.array_equal(decoded[..., ::-1], thumbnail.picture)
        assert image["alt"] == thumbnail.name


def test_the_picture_is_the_size_its_layout_says(tmp_path: Path) -> None:
    for data in (synthetic(), synthetic(flagged=40, uncalibrated=False), synthetic(flagged=0)):
        write_report(tmp_path / "p.png", data)
        pixels, _ = read_image(tmp_path / "p.png")
        places = layout(data)
        assert pixels.shape == (places.height, places.width, 3)
        # The sections follow one another down the picture, within it.
        bottoms = [top + height for _, top, height in places.sections]
        tops = [top for _, top, _ in places.sections]
        assert tops[1:] == bottoms[:-1] and bottoms[-1] < places.height
        # White margins all round.
        assert (pixels[:10] == 1).all() and (pixels[:, :20] == 1).all()
    # More flagged patches than the picture lists: it says how many more.
    places = layout(synthetic(flagged=40))
    assert len(places.flagged) == 1 + 12 + 1
    assert places.flagged[-1].startswith("... and 28 more")


def test_a_session_report_and_the_command_line(
    simulated_session: tuple[SessionResult, Path], tmp_path: Path, cli: Cli
) -> None:
    from portray.display import load_profile

    result, photos = simulated_session
    measured = result.fitted.measurements
    data = session_report(
        result.fitted,
        result.verification_truth,
        result.delta_e_calibrated,
        result.delta_e_uncalibrated,
        MEASUREMENTS,
    )
    assert data.names[0] == "1 dark skin" and data.names[-1] == "24 black 2"
    assert [t.name for t in data.thumbnails] == [p.name for p in measured.photos]
    assert all(t.picture.shape[1] == THUMB_WIDTH for t in data.thumbnails)
    assert "ColorChecker" in data.thumbnails[0].role
    assert "light box" in data.thumbnails[1].role
    assert "transparency reference" in data.thumbnails[-1].role

    # The registration drawn: the chart's squares, the sheets' markers and
    # patch boxes, on the photograph as it is shown; nothing on the blank
    # light box.
    for index, thumbnail in enumerate(data.thumbnails):
        plain, _ = _small(read_photo(measured.photos[index])[0])
        changed = (np.abs(thumbnail.picture.astype(int) - plain).max(axis=2) > 24).sum()
        if index == 1:
            assert np.array_equal(thumbnail.picture, plain)
        else:
            assert changed > (24 * 4 if index == 0 else 2000), (thumbnail.name, changed)
    # The starting profile, judged against the measurements, does far worse.
    uncalibrated = verification_delta_e(load_profile("film-recorder"), measured)
    assert uncalibrated.shape == (24,) and uncalibrated.mean() > 3 * data.calibrated.mean()
    # Through the command line, on the session's photographs.
    run = cli("calibrate", "--photos", str(photos), "-o", str(tmp_path / "p.json"))
    assert run.returncode == 0, run.stderr
    assert sorted(os.listdir(tmp_path)) == ["p.html", "p.json", "p.png"]
    assert f"wrote {tmp_path / 'p.json'}, {tmp_path / 'p.png'} and {tmp_path / 'p.html'}" in (
        run.stdout
    )
    page = parse((tmp_path / "p.html").read_text(encoding="utf-8"))
    text = " ".join(page.text)
    assert len(page.images) == len(measured.photos)
    assert "Uncalibrated (the starting profile): ΔE00 mean" in text
    assert f"judged against {MEASUREMENTS}" in text
