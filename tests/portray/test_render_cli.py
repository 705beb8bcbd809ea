"""`portray render`: the files it writes, its options, Ctrl-C."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from portray.imageio import read_image

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_exr_holds_xyz_with_chromaticities(tmp_path: Path, cli: Cli) -> None:
    out = tmp_path / "glass8.exr"
    result = cli("render", str(SCENES / "glass8.scn"), "-o", str(out), "--size", "64x48")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"wrote {out} (XYZ, 64x48)")
    pixels, attributes = read_image(out)
    assert pixels.shape == (48, 64, 3)
    assert np.isfinite(pixels).all() and pixels.min() >= 0
    assert tuple(attributes["chromaticities"]) == pytest.approx((1, 0, 0, 1, 0, 0, 1 / 3, 1 / 3))
    assert "glass8.scn" in attributes["portray:scene"]
    assert "6 optimised spectral samples" in attributes["portray:settings"]


def test_png_is_an_srgb_preview(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "gray.scn"
    scene.write_text("background light gray\n")
    out = tmp_path / "gray.png"
    assert cli("render", str(scene), "-o", str(out), "--size", "16x8").returncode == 0
    pixels, _ = read_image(out)
    assert pixels.shape == (8, 16, 3)
    # Linear 0.8, neutral, encodes to 231 of 255 in sRGB.
    assert np.array_equal(np.round(pixels * 255), np.full((8, 16, 3), 231.0))


def test_settings_change_the_image(tmp_path: Path, cli: Cli) -> None:
    outputs = {}
    for name, options in {
        "default": [],
        "no-aa": ["--no-aa"],
        "bands": ["--bands", "3"],
        "depth": ["--max-depth", "0"],
    }.items():
        out = tmp_path / f"{name}.exr"
        result = cli(
            "render", str(SCENES / "glass8.scn"), "-o", str(out), "--size", "40x40", *options
        )
        assert result.returncode == 0, result.stderr
        outputs[name] = read_image(out)[0]
    for name in ["no-aa", "bands", "depth"]:
        assert not np.array_equal(outputs[name], outputs["default"]), name


@pytest.mark.parametrize(
    ("options", "words"),
    [
        (["--size", "0x10"], "each side must be 1 to 65536"),
        (["--size", "big"], "expected WIDTHxHEIGHT"),
        (["--bands", "0"], "at least 1"),
        (["--aa-threshold", "-1"], "at least 0"),
        (["--aa-threshold", "nan"], "finite number"),
        (["--no-aa", "--aa-threshold", "0.1"], "not allowed with argument"),
        (["--threads", "x"], "whole number"),
    ],
)
def test_bad_options_are_usage_errors(
    tmp_path: Path, options: list[str], words: str, cli: Cli
) -> None:
    out = tmp_path / "x.exr"
    result = cli("render", str(SCENES / "glass8.scn"), "-o", str(out), *options)
    assert result.returncode == 2
    assert words in result.stderr
    assert not out.exists()


def test_unsupported_output_is_refused_before_rendering(tmp_path: Path, cli: Cli) -> None:
    result = cli("render", str(SCENES / "glass8.scn"), "-o", str(tmp_path / "x.gif"))
    assert result.returncode == 2 and "cannot write '.gif' files: expected .exr" in result.stderr
    assert "rendering" not in result.stderr
    result = cli(
        "render", str(SCENES / "glass8.scn"), "-o", str(tmp_path / "x.png"), "--display", "x"
    )
    assert result.returncode == 1 and "x: no such profile" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_bad_scene_fails_cleanly(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "bad.scn"
    scene.write_text("object is sphere at (0,0)\n")
    result = cli("render", str(scene), "-o", str(tmp_path / "x.exr"))
    assert result.returncode == 1
    assert result.stderr.startswith(f"portray: error: {scene}:1:25: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.scn"]


def test_render_compiles_a_stale_scene(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "s.scn"
    scene.write_text("camera at (0,0,10) object is white sphere at (0,0,0)\n")
    assert cli("render", str(scene), "-o", str(tmp_path / "a.png"), "--size", "8x8").returncode == 0
    assert (tmp_path / "s.csd").exists()


def test_ctrl_c_stops_a_render_promptly_and_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "big.exr"
    process = subprocess.Popen(
        [
            sys.executable,
            "-I",
            "-m",
            "portray",
            "render",
            str(SCENES / "glass8.scn"),
            "-o",
            str(out),
            "--size",
            "4000x4000",
            "--aa-threshold",
            "0",
            "--aa-depth",
            "3",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell that starts jobs in the background makes them ignore SIGINT,
        # and a child inherits that; restore the default so Python handles it.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        time.sleep(2.0)
        assert process.poll() is None, "still rendering"
        interrupted = time.monotonic()
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert time.monotonic() - interrupted < 5.0
    assert process.returncode == 130
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("arguments", "line"),
    [
        (
            ["render", str(SCENES / "glass8.scn"), "-o", "{out}/x.exr", "--max-depth", "257"],
            "portray render: error: --max-depth is at most 256, not 257",
        ),
        (
            ["render", str(SCENES / "glass8.scn"), "-o", "{out}/x.exr", "--bands", "513"],
            "portray render: error: bands is at most 512, not 513",
        ),
        (
            ["dither", "{out}/none.exr", "--preview", "{out}/x.gif"],
            "portray dither: error: {out}/x.gif: cannot write '.gif' files: expected .exr",
        ),
    ],
)
def test_values_refused_after_parsing_are_one_usage_line(
    tmp_path: Path, arguments: list[str], line: str, cli: Cli
) -> None:
    result = cli(*(argument.format(out=tmp_path) for argument in arguments))
    assert result.returncode == 2
    assert result.stderr.startswith(line.format(out=tmp_path)) and result.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
