"""Pictures streamed to their files band by band (issue 21, items 1-2):
every format bit-identical to the whole-frame render written at once, in
process and on a ``local:2`` cluster, with band sizes that do not divide
the picture; a failure mid-stream leaves nothing at the destination."""

from __future__ import annotations

import os
import random
import resource
import subprocess
import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from portray.compiler import compiled_scene
from portray.display import (
    EQUAL_ENERGY_WHITE,
    DisplayOptions,
    load_profile,
    xyz_to_device_codes,
)
from portray.display.colorimetry import bradford_adaptation
from portray.imageio import image_stream, read_image
from portray.libimg import channel_paths, libimg_stream, read_libimg
from portray.pictures import Picture, write_picture, write_xyz_bands
from portray.rendering import BandedRender, RenderSettings, band_rows, bands_of, render_compiled

if TYPE_CHECKING:
    from portray.distributed import Cluster

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SRGB = load_profile("srgb")
# A fixed date: OpenEXR and TIFF files otherwise carry the time of writing.
ATTRIBUTES = {"DateTime": "2026:12:18 12:00:00", "portray:scene": "glass8.scn"}
# (output name, explicit display, run-length): every form a render writes.
FORMS = [
    ("xyz.exr", False, False),
    ("linear.exr", True, False),
    ("codes.png", False, False),
    ("codes.jpg", False, False),
    ("codes.tif", False, False),
    ("expanded", False, False),
    ("runs", False, True),
]


@pytest.fixture(scope="module")
def glass8() -> object:
    return compiled_scene(SCENES / "glass8.scn")


def _write_whole(folder: Path, name: str, xyz: np.ndarray, white: np.ndarray, **form: bool) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_picture(
        folder / name,
        Picture(xyz=xyz, white=white),
        SRGB,
        form["explicit"],
        run_length=form["run_length"],
        attributes=ATTRIBUTES,
    )


def _write_streamed(
    folder: Path,
    name: str,
    bands: Iterable[np.ndarray],
    size: tuple[int, int],
    white: np.ndarray,
    **form: bool,
) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    return write_xyz_bands(
        folder / name,
        bands,
        size,
        white,
        SRGB,
        form["explicit"],
        run_length=form["run_length"],
        attributes=ATTRIBUTES,
    )


def _files(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in sorted(folder.iterdir())}


def _check_identical(
    folder: Path, whole_xyz: np.ndarray, white: np.ndarray, streamed: Iterable[np.ndarray]
) -> None:
    """Each form written from the whole frame and from ``streamed`` (bands
    of the same frame, made afresh for each form): the same bytes."""
    height, width = whole_xyz.shape[:2]
    bands = list(streamed)
    assert sum(band.shape[0] for band in bands) == height
    for name, explicit, run_length in FORMS:
        if name == "expanded" and width != height:
            continue
        form = {"explicit": explicit, "run_length": run_length}
        _write_whole(folder / "whole", name, whole_xyz, white, **form)
        _write_streamed(folder / "streamed", name, iter(bands), (width, height), white, **form)
    assert _files(folder / "streamed") == _files(folder / "whole")


def test_banded_render_gives_the_whole_frame_pixels(glass8: object) -> None:
    settings = RenderSettings(width=61, height=43)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    for rows in (1, 5, 13, 42, 43, 100):
        stream = BandedRender(glass8, settings, rows=rows)  # type: ignore[arg-type]
        bands = list(stream)
        assert [band.shape[0] for band in bands] == [h for _, _, _, h in stream.regions]
        assert np.array_equal(np.concatenate(bands), whole.xyz), rows
        assert np.array_equal(stream.white, whole.white)
        # The rows of corners between bands are traced by both: only more
        # primary rays (and what they lead to), the same pixels refined.
        assert stream.counters["refined_pixels"] == whole.counters["refined_pixels"]
        assert stream.counters["primary_rays"] >= whole.counters["primary_rays"]


def test_banded_progress_counts_the_tiles_of_every_band(glass8: object) -> None:
    seen: list[tuple[int, int]] = []
    settings = RenderSettings(width=70, height=50, tile_size=16)
    stream = BandedRender(glass8, settings, lambda d, t: seen.append((d, t)), rows=20)  # type: ignore[arg-type]
    list(stream)
    # 5 tiles across; bands of 20, 20 and 10 rows: 2, 2 and 1 tiles down.
    assert seen[-1] == (25, 25) and {total for _, total in seen} == {25}
    assert [done for done, _ in seen] == sorted(done for done, _ in seen)


def test_every_format_streamed_in_process_is_bit_identical(glass8: object, tmp_path: Path) -> None:
    for width, height, rows in [(47, 47, 6), (53, 38, 11)]:
        settings = RenderSettings(width=width, height=height)
        whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
        stream = BandedRender(glass8, settings, rows=rows)  # type: ignore[arg-type]
        _check_identical(tmp_path / f"{width}x{height}", whole.xyz, whole.white, stream)


def test_streamed_pixels_are_the_whole_frames_device_codes(glass8: object, tmp_path: Path) -> None:
    """Against the display pipeline run on the whole frame at once, not
    only against the writer's own whole-picture path."""
    settings = RenderSettings(width=45, height=45)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    codes = {
        bits: xyz_to_device_codes(whole.xyz, SRGB, whole.white, DisplayOptions(), bits)
        for bits in (8, 16)
    }
    for name, explicit, run_length in FORMS:
        stream = BandedRender(glass8, settings, rows=7)  # type: ignore[arg-type]
        form = {"explicit": explicit, "run_length": run_length}
        _write_streamed(tmp_path, name, stream, (45, 45), stream.white, **form)
    # XYZ files are relative to equal-energy white: the render's own white
    # (of its spectral samples) adapted to it, in float32.
    adaptation = bradford_adaptation(whole.white, EQUAL_ENERGY_WHITE).T.astype(np.float32)
    assert np.array_equal(read_image(tmp_path / "xyz.exr")[0], whole.xyz @ adaptation)
    assert np.array_equal(np.round(read_image(tmp_path / "codes.png")[0] * 255), codes[8])
    assert np.array_equal(np.round(read_image(tmp_path / "codes.tif")[0] * 65535), codes[16])
    assert np.array_equal(read_libimg(tmp_path / "expanded"), codes[8])
    assert np.array_equal(read_libimg(tmp_path / "runs"), codes[8])


def test_seeded_sizes_and_bands_are_bit_identical(glass8: object, tmp_path: Path) -> None:
    rng = random.Random(2112)
    for case in range(6):
        width = rng.randint(1, 40)
        height = width if rng.random() < 0.4 else rng.randint(1, 40)
        rows = rng.randint(1, height + 3)
        settings = RenderSettings(width=width, height=height, tile_size=rng.choice([8, 16, 32]))
        whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
        stream = BandedRender(glass8, settings, rows=rows)  # type: ignore[arg-type]
        _check_identical(tmp_path / str(case), whole.xyz, whole.white, stream)


def test_band_rows_follow_the_width_and_the_tiles() -> None:
    rng = random.Random(5)
    for _ in range(200):
        width, tile = rng.randint(1, 70000), rng.choice([8, 16, 32, 64])
        rows = band_rows(width, tile)
        assert rows >= 1 and (rows % tile == 0 or rows < tile)
        assert rows * width <= max(1 << 19, width)
        region = (rng.randint(0, 9), rng.randint(0, 9), width, rng.randint(1, 300))
        bands = bands_of(region, rows)
        assert [b[1] for b in bands] == list(range(region[1], region[1] + region[3], rows))
        assert sum(b[3] for b in bands) == region[3]


class _Failing(Exception):
    pass


def _failing_after(bands: Iterable[np.ndarray], count: int) -> Iterator[np.ndarray]:
    for index, band in enumerate(bands):
        if index == count:
            raise _Failing
        yield band


def test_a_failure_mid_stream_leaves_nothing_at_the_destination(
    glass8: object, tmp_path: Path
) -> None:
    settings = RenderSettings(width=40, height=40)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    kept = tmp_path / "kept"
    for name, explicit, run_length in FORMS:
        form = {"explicit": explicit, "run_length": run_length}
        _write_whole(kept, name, whole.xyz[::-1].copy(), whole.white, **form)
    before = _files(kept)
    for name, explicit, run_length in FORMS:
        for count in (0, 1, 3):
            bands = _failing_after(BandedRender(glass8, settings, rows=9), count)  # type: ignore[arg-type]
            form = {"explicit": explicit, "run_length": run_length}
            with pytest.raises(_Failing):
                _write_streamed(tmp_path / "new", name, bands, (40, 40), whole.white, **form)
            with pytest.raises(_Failing):
                again = _failing_after((whole.xyz[top : top + 9] for top in range(0, 40, 9)), count)
                _write_streamed(kept, name, again, (40, 40), whole.white, **form)
    # Nothing new, no temporary left, and what was there unchanged.
    assert os.listdir(tmp_path / "new") == []
    assert _files(kept) == before


def test_rows_missing_or_too_many_write_nothing(tmp_path: Path) -> None:
    for name in ("short.png", "short.exr", "short.tif"):
        dtype = np.float32 if name.endswith(".exr") else np.uint8
        with (
            pytest.raises(ValueError, match="3 of the image's 4 rows"),
            image_stream(tmp_path / name, 5, 4, 3, dtype) as stream,
        ):
            stream.write(np.zeros((3, 5, 3), dtype))
        with (
            pytest.raises(ValueError, match="rows 3 to 5 of an image 4 rows high"),
            image_stream(tmp_path / name, 5, 4, 3, dtype) as stream,
        ):
            stream.write(np.zeros((3, 5, 3), dtype))
            stream.write(np.zeros((2, 5, 3), dtype))
    with (
        pytest.raises(ValueError, match="2 of the picture's 4 rows"),
        libimg_stream(tmp_path / "short", 4, 4) as pictured,
    ):
        pictured.write(np.zeros((2, 4, 3), np.uint8))
    assert os.listdir(tmp_path) == []


def test_the_expanded_form_refuses_a_non_square_picture_before_any_band(
    tmp_path: Path,
) -> None:
    def bands() -> Iterator[np.ndarray]:
        raise AssertionError("no band is rendered for a picture that cannot be written")
        yield np.zeros((1, 1, 3))  # pragma: no cover

    with pytest.raises(ValueError, match="the expanded form holds square images only, not 4x3"):
        write_xyz_bands(tmp_path / "thing", bands(), (4, 3), np.ones(3), SRGB, False)
    assert os.listdir(tmp_path) == []


def _render_command(
    output: Path, *options: str, limit: int | None = None
) -> subprocess.CompletedProcess[str]:
    def limited() -> None:
        if limit is not None:
            hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))

    return subprocess.run(
        [
            *(sys.executable, "-B", "-I", "-m", "portray", "render", str(SCENES / "glass8.scn")),
            *("-o", str(output), "--size", "150x150", "-q", *options),
        ],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
        preexec_fn=limited,
    )


def test_a_file_size_limit_mid_stream_leaves_nothing(tmp_path: Path) -> None:
    """The render command under RLIMIT_FSIZE, cut partway into the file:
    one error line naming the file, nothing at the destination."""
    for name, limit in [("cut.png", 1400), ("cut.exr", 6000), ("cut.tif", 2500), ("cut", 1000)]:
        result = (
            _render_command(tmp_path / name, "--rle", limit=limit)
            if name == "cut"
            else (_render_command(tmp_path / name, limit=limit))
        )
        assert result.returncode != 0, name
        assert "portray: error:" in result.stderr and "cannot write" in result.stderr, result.stderr
        assert os.listdir(tmp_path) == [], (name, os.listdir(tmp_path))


def test_the_render_command_streams_bit_identical_files(glass8: object, tmp_path: Path) -> None:
    settings = RenderSettings(width=150, height=150)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    codes = xyz_to_device_codes(whole.xyz, SRGB, whole.white, DisplayOptions(), 8)
    assert _render_command(tmp_path / "a.png").returncode == 0
    assert _render_command(tmp_path / "a.exr").returncode == 0
    assert _render_command(tmp_path / "a", "--rle").returncode == 0
    assert np.array_equal(np.round(read_image(tmp_path / "a.png")[0] * 255), codes)
    adaptation = bradford_adaptation(whole.white, EQUAL_ENERGY_WHITE).T.astype(np.float32)
    assert np.array_equal(read_image(tmp_path / "a.exr")[0], whole.xyz @ adaptation)
    assert np.array_equal(read_libimg(tmp_path / "a"), codes)
    assert all(path.exists() for path in channel_paths(tmp_path / "a"))


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    from portray.distributed import Cluster

    with Cluster("local:2") as started:
        yield started


def _recorder(seen: list[tuple[int, int]]) -> Callable[[int, int], None]:
    return lambda done, total: seen.append((done, total))


def test_cluster_bands_are_bit_identical(cluster: Cluster, glass8: object, tmp_path: Path) -> None:
    settings = RenderSettings(width=47, height=47)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    for unit in (None, 13, 47, 64):
        seen: list[tuple[int, int]] = []
        stream = cluster.render_bands(glass8, settings, _recorder(seen), unit)  # type: ignore[arg-type]
        bands = list(stream)
        assert np.array_equal(np.concatenate(bands), whole.xyz), unit
        assert stream.counters["refined_pixels"] == whole.counters["refined_pixels"]
        total = sum(len(units) for units in stream.bands)
        assert [done for done, _ in seen] == list(range(1, total + 1))
        if unit is None:
            # Strips as wide as the frame, at least four a worker.
            assert len(stream.bands) >= 8 and all(len(units) == 1 for units in stream.bands)
    for unit in (None, 13):
        stream = cluster.render_bands(glass8, settings, unit=unit)  # type: ignore[arg-type]
        _check_identical(tmp_path / str(unit), whole.xyz, whole.white, stream)


def test_cluster_bands_hold_few_units_at_a_time(cluster: Cluster, glass8: object) -> None:
    """However many bands, the units out at once stay within the window
    beyond the next band: nothing waits for the whole frame."""
    from portray import distributed

    settings = RenderSettings(width=64, height=120)
    stream = cluster.render_bands(glass8, settings, unit=8)  # type: ignore[arg-type]
    submitted: list[int] = []
    real = cluster._submit

    def counting(*arguments: object) -> object:
        submitted.append(arguments[5][1])  # type: ignore[index]
        return real(*arguments)  # type: ignore[arg-type]

    cluster._submit = counting  # type: ignore[method-assign,assignment]
    try:
        for index, band in enumerate(stream):
            # When band `index` is given, no unit more than a window's
            # worth of units beyond it has been asked for.
            ahead = [y for y in submitted if y > index * 8]
            assert len(ahead) <= distributed.STREAM_WINDOW_UNITS * cluster.workers + 8, index
            assert band.shape == (8, 64, 3)
    finally:
        del cluster._submit
    assert len(submitted) == 15 * 8


def test_the_render_command_on_a_cluster_streams_bit_identical_files(
    glass8: object, tmp_path: Path
) -> None:
    settings = RenderSettings(width=150, height=150)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    codes = xyz_to_device_codes(whole.xyz, SRGB, whole.white, DisplayOptions(), 8)
    result = _render_command(tmp_path / "a.png", "--scheduler", "local:2")
    assert result.returncode == 0, result.stderr
    assert np.array_equal(np.round(read_image(tmp_path / "a.png")[0] * 255), codes)
