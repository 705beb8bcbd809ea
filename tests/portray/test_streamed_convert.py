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


def _reduced_whole(
    source: Path,
    name: Path,
    method: str,
    colors: int,
    preview: Path | None,
    run_length: bool,
    diffusion: bool = False,
) -> list[Path]:
    """What dither and mclut wrote before they read in bands."""
    from portray.atomic import atomic_group
    from portray.palette import diffused_dither, median_cut, ordered_dither, write_indexed
    from portray.pictures import Picture, device_codes

    srgb, options = load_profile("srgb"), DisplayOptions()
    codes = device_codes(read_picture(source, srgb), srgb, options, bits=8)
    if method == "dither":
        image = diffused_dither(codes) if diffusion else ordered_dither(codes, srgb)
    else:
        image = median_cut(codes, colors, diffusion=diffusion)
    with atomic_group() as files:
        written = list(write_indexed(name, image, run_length=run_length, group=files))
        if preview is not None:
            shown = Picture(codes=image.to_rgb(), bits=8, profile=srgb)
            written += write_picture(preview, shown, srgb, True, options, group=files)
    return written


@pytest.mark.parametrize("seed", range(6))
def test_dither_and_mclut_in_bands_write_what_the_whole_picture_does(
    tmp_path: Path, seed: int
) -> None:
    from portray.palette.reduce import reduce_picture

    rng = np.random.default_rng(100 + seed)
    side = int(rng.integers(5, 60))
    width, height = (side, side) if seed % 2 else (int(rng.integers(5, 60)), side)
    srgb = load_profile("srgb")
    for kind in ("xyz.exr", "codes8.png", "codes16.tif"):
        source = _input(tmp_path, kind, rng, width, height)
        for method, diffusion in (
            ("dither", False),
            ("mclut", False),
            ("dither", True),
            ("mclut", True),
        ):
            colors = int(rng.integers(2, 257))
            preview_name = (None, "p.png", "p.tif", "p.exr")[int(rng.integers(4))]
            run_length = width != height or bool(rng.integers(2))
            folders = [tmp_path / "whole", tmp_path / "bands"]
            for folder in folders:
                folder.mkdir(exist_ok=True)
            whole = _reduced_whole(
                source,
                folders[0] / "out",
                method,
                colors,
                folders[0] / preview_name if preview_name else None,
                run_length,
                diffusion,
            )
            done = reduce_picture(
                open_picture(source, srgb),
                folders[1] / "out",
                method,
                srgb,
                DisplayOptions(),
                colors=colors,
                diffusion=diffusion,
                run_length=run_length,
                preview=folders[1] / preview_name if preview_name else None,
                rows=int(rng.integers(1, height + 2)),
            )
            assert [p.name for p in done.written] == [p.name for p in whole]
            assert _files(done.written) == _files(whole), (kind, method, diffusion, preview_name)
