"""`portray render --display`, LIBIMG outputs, `convert`, `dither` and
`mclut` on the command line, and their bad-input errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from portray.display import load_profile, xyz_to_device_codes
from portray.imageio import read_image, write_image, write_xyz_exr
from portray.libimg import read_libimg, write_libimg
from portray.palette import read_indexed

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(scope="module")
def glass8_exr(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("render") / "glass8.exr"
    command = [sys.executable, "-I", "-m", "portray", "render", str(SCENES / "glass8.scn")]
    result = subprocess.run(
        [*command, "-o", str(out), "--size", "64x64"], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    return out


def test_render_for_a_display_and_as_libimg(tmp_path: Path, cli: Cli) -> None:
    png, stem = tmp_path / "glass8.png", tmp_path / "glass8"
    scene = str(SCENES / "glass8.scn")
    result = cli("render", scene, "--display", "srgb", "-o", str(png), "--size", "64x64")
    assert result.returncode == 0, result.stderr
    assert "8-bit srgb" in result.stdout
    pixels, attributes = read_image(png)
    assert "srgb" in attributes["portray:display"]
    result = cli("render", scene, "-o", str(stem), "--size", "64x64")
    assert result.returncode == 0, result.stderr
    assert "LIBIMG" in result.stdout
    for suffix in (".red", ".grn", ".blu"):
        assert (tmp_path / f"glass8{suffix}").stat().st_size == 64 * 64
    # The LIBIMG planes are the PNG's code values.
    assert np.array_equal(read_libimg(stem), np.round(pixels * 255).astype(np.uint8))


def test_non_square_libimg_needs_the_run_length_form(tmp_path: Path, cli: Cli) -> None:
    scene = str(SCENES / "glass8.scn")
    result = cli("render", scene, "-o", str(tmp_path / "wide"), "--size", "40x30")
    assert result.returncode == 1
    assert "square images only" in result.stderr and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []
    result = cli("render", scene, "-o", str(tmp_path / "wide"), "--size", "40x30", "--rle")
    assert result.returncode == 0, result.stderr
    assert read_libimg(tmp_path / "wide").shape == (30, 40, 3)


def test_convert_between_every_form(tmp_path: Path, glass8_exr: Path, cli: Cli) -> None:
    profile = load_profile("comtal-crt")
    xyz, _ = read_image(glass8_exr)
    expected = xyz_to_device_codes(xyz, profile)
    steps = [
        (glass8_exr, tmp_path / "a", ["--display", "comtal-crt", "--rle"]),
        (
            tmp_path / "a",
            tmp_path / "b.png",
            ["--display", "comtal-crt", "--from-display", "comtal-crt"],
        ),
        (
            tmp_path / "b.png",
            tmp_path / "c.tif",
            ["--display", "comtal-crt", "--from-display", "comtal-crt"],
        ),
        (
            tmp_path / "c.tif",
            tmp_path / "d",
            ["--display", "comtal-crt", "--from-display", "comtal-crt"],
        ),
    ]
    for source, target, options in steps:
        result = cli("convert", str(source), str(target), *options)
        assert result.returncode == 0, result.stderr
    # Code values of one display survive every container exactly.
    assert np.array_equal(read_libimg(tmp_path / "a"), expected)
    assert np.array_equal(read_libimg(tmp_path / "d"), expected)
    tiff, _ = read_image(tmp_path / "c.tif")
    assert np.array_equal(np.round(tiff * 65535 / 257).astype(np.uint8), expected)


def test_convert_xyz_and_linear_exr(tmp_path: Path, glass8_exr: Path, cli: Cli) -> None:
    linear, again = tmp_path / "linear.exr", tmp_path / "again.exr"
    assert cli("convert", str(glass8_exr), str(linear), "--display", "srgb").returncode == 0
    pixels, attributes = read_image(linear)
    assert tuple(attributes["chromaticities"]) == pytest.approx(
        (0.64, 0.33, 0.3, 0.6, 0.15, 0.06, 0.3127, 0.329)
    )
    assert pixels.min() >= 0 and pixels.max() <= 1
    # Linear RGB back to XYZ: in-gamut colours return to the original.
    assert cli("convert", str(linear), str(again)).returncode == 0
    original, _ = read_image(glass8_exr)
    back, attributes = read_image(again)
    inside = np.all((pixels > 1e-4) & (pixels < 0.999), axis=2)
    assert inside.mean() > 0.5
    assert back[inside] == pytest.approx(original[inside], abs=2e-5)
    assert "glass8.scn" in attributes["portray:scene"]


def test_mclut_and_dither(tmp_path: Path, glass8_exr: Path, cli: Cli) -> None:
    result = cli(
        "mclut", str(glass8_exr), "-o", str(tmp_path / "m"), "--preview", str(tmp_path / "m.png")
    )
    assert result.returncode == 0, result.stderr
    image = read_indexed(tmp_path / "m")
    assert image.indices.shape == (64, 64)
    preview, _ = read_image(tmp_path / "m.png")
    assert np.array_equal(np.round(preview * 255).astype(np.uint8), image.to_rgb())
    result = cli("dither", str(glass8_exr), "-o", str(tmp_path / "d"), "--diffusion")
    assert result.returncode == 0, result.stderr
    assert read_indexed(tmp_path / "d").indices.max() < 216
    # Without -o the files go beside the input.
    copy = tmp_path / "pic.exr"
    copy.write_bytes(glass8_exr.read_bytes())
    assert cli("mclut", str(copy), "--colors", "16").returncode == 0
    assert read_indexed(tmp_path / "pic").used <= 16


def _profile_file(tmp_path: Path, change: dict[str, object]) -> Path:
    document = {**load_profile("srgb").to_json(), **change}
    path = tmp_path / "profile.json"
    path.write_text(json.dumps(document))
    return path


def test_bad_input_gets_a_clear_error(tmp_path: Path, glass8_exr: Path, cli: Cli) -> None:
    out = tmp_path / "out"
    out.mkdir()
    write_libimg(tmp_path / "pair", np.zeros((8, 8, 3), dtype=np.uint8))
    (tmp_path / "pair.blu").write_bytes(bytes(16))
    write_libimg(tmp_path / "cut", np.zeros((8, 8, 3), dtype=np.uint8), run_length=True)
    (tmp_path / "cut.grn").write_bytes((tmp_path / "cut.grn").read_bytes()[:-1])
    (tmp_path / "odd.red").write_bytes(bytes(10))
    for suffix in (".grn", ".blu"):
        (tmp_path / f"odd{suffix}").write_bytes(bytes(10))
    (tmp_path / "junk.png").write_bytes(b"not a png at all")
    cases = [
        (["convert", str(glass8_exr), str(out / "x.png"), "--display", "nope"], "no such profile"),
        (
            [
                "convert",
                str(glass8_exr),
                str(out / "x.png"),
                "--display",
                str(_profile_file(tmp_path, {"version": 9})),
            ],
            "version: this portray reads version 1",
        ),
        (["convert", str(tmp_path / "pair"), str(out / "x.png")], "channel files do not match"),
        (["convert", str(tmp_path / "cut"), str(out / "x.png")], "truncated"),
        (["convert", str(tmp_path / "odd"), str(out / "x.png")], "neither a run-length file"),
        (["convert", str(tmp_path / "junk.png"), str(out / "x.png")], "cannot read the image"),
        (["convert", str(tmp_path / "missing.exr"), str(out / "x.png")], "no such file"),
        (["mclut", str(tmp_path / "cut"), "-o", str(out / "m")], "truncated"),
    ]
    for arguments, words in cases:
        result = cli(*arguments)
        assert result.returncode == 1, (arguments, result.stderr)
        assert words in result.stderr, (arguments, result.stderr)
        assert "Traceback" not in result.stderr
    assert list(out.iterdir()) == [], "nothing is written on failure"
    result = cli("convert", str(glass8_exr), str(out / "x.gif"))
    assert result.returncode == 2 and "cannot write '.gif' files" in result.stderr


def test_standard_inputs_are_code_values_of_from_display(tmp_path: Path, cli: Cli) -> None:
    codes = np.array([[[255, 0, 0], [0, 128, 255]]], dtype=np.uint8)
    write_image(tmp_path / "in.png", codes)
    assert cli("convert", str(tmp_path / "in.png"), str(tmp_path / "out.exr")).returncode == 0
    xyz, _ = read_image(tmp_path / "out.exr")
    # sRGB code values decoded and adapted to equal-energy white, as XYZ.
    import colour

    expected = colour.RGB_to_XYZ(
        codes / 255.0,
        "sRGB",
        illuminant=np.array([1 / 3, 1 / 3]),
        chromatic_adaptation_transform="Bradford",
        apply_cctf_decoding=True,
    )
    assert xyz == pytest.approx(expected, abs=5e-4)
    write_xyz_exr(tmp_path / "xyz.exr", xyz, {})
    assert cli("convert", str(tmp_path / "xyz.exr"), str(tmp_path / "back.png")).returncode == 0
    back, _ = read_image(tmp_path / "back.png")
    assert np.array_equal(np.round(back * 255).astype(np.uint8), codes)
