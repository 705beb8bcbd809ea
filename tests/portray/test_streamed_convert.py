"""`portray convert` reads its picture a band at a time
(portray.picture_bands): every input form, converted to every output
form, comes out byte for byte as the whole-picture path writes it, with
bands that do not divide the picture; a file damaged in a later band is
refused and nothing is written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from portray.display import DisplayOptions, load_profile
from portray.imageio import ImageReadError, write_image, write_xyz_exr
from portray.libimg import write_libimg
from portray.picture_bands import open_picture, write_picture_bands
from portray.pictures import read_picture, write_picture

INPUTS = ("xyz.exr", "linear.exr", "codes16.tif", "codes8.png", "codes8.jpg", "libimg")
OUTPUTS = ("out.exr", "out.png", "out.tif", "out")


def _input(folder: Path, kind: str, rng: np.random.Generator, width: int, height: int) -> Path:
    """A picture of ``kind`` with smooth colours and a few hot pixels."""
    base = rng.uniform(0.0, 1.0, (height, width, 3))
    base[rng.random((height, width)) < 0.01] *= 8.0
    if kind == "xyz.exr":
        path = folder / kind
        write_xyz_exr(path, base.astype(np.float32), {})
    elif kind == "linear.exr":
        path = folder / kind
        chromaticities = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)
        write_image(path, base.astype(np.float32), {"chromaticities": chromaticities})
    elif kind == "codes16.tif":
        path = folder / kind
        write_image(path, (np.clip(base, 0, 1) * 65535).astype(np.uint16))
    elif kind == "libimg":
        path = folder / "picture"
        write_libimg(path, (np.clip(base, 0, 1) * 255).astype(np.uint8), run_length=True)
    else:
        path = folder / kind
        write_image(path, (np.clip(base, 0, 1) * 255).astype(np.uint8))
    return path


def _files(paths: list[Path]) -> list[bytes]:
    """The files' bytes with the write time blanked (OpenEXR's capDate,
    TIFF's DateTime, to the second: two writes may straddle a second)."""
    stamp = re.compile(rb"\d{4}:\d\d:\d\d \d\d:\d\d:\d\d")
    return [stamp.sub(b"-" * 19, path.read_bytes()) for path in paths]


@pytest.mark.parametrize("seed", range(8))
def test_a_streamed_conversion_is_the_whole_ones_byte_for_byte(tmp_path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    width, height = int(rng.integers(3, 70)), int(rng.integers(3, 70))
    srgb, film = load_profile("srgb"), load_profile("film-recorder")
    options = DisplayOptions(gamut=("clip", "desaturate")[seed % 2])
    for kind in INPUTS:
        source = _input(tmp_path, kind, rng, width, height)
        for output in OUTPUTS:
            profile = (srgb, film)[int(rng.integers(2))]
            explicit = bool(rng.integers(2))
            whole_folder, band_folder = tmp_path / "whole", tmp_path / "bands"
            whole_folder.mkdir(exist_ok=True)
            band_folder.mkdir(exist_ok=True)
            whole = write_picture(
                whole_folder / output,
                read_picture(source, srgb),
                profile,
                explicit,
                options,
                run_length=True,
                attributes={"Software": "test"},
            )
            rows = int(rng.integers(1, height + 2))
            picture = open_picture(source, srgb)
            banded = write_picture_bands(
                band_folder / output,
                picture,
                profile,
                explicit,
                options,
                run_length=True,
                attributes={"Software": "test"},
                rows=rows,
            )
            assert [p.name for p in banded] == [p.name for p in whole], (kind, output)
            assert _files(banded) == _files(whole), (kind, output, rows)


def test_damage_in_a_later_band_refuses_the_file_and_writes_nothing(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    source = _input(tmp_path, "codes8.jpg", rng, 64, 256)
    data = source.read_bytes()
    source.write_bytes(data[: len(data) * 3 // 4])  # the last rows cut off
    srgb = load_profile("srgb")
    with pytest.raises(ImageReadError, match=r"codes8\.jpg"):
        write_picture_bands(tmp_path / "out.png", open_picture(source, srgb), srgb, False, rows=8)
    assert not (tmp_path / "out.png").exists()
