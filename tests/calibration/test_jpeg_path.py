"""The 8-bit JPEG path: photographs decoded from their DCT coefficients
without rounding (calibration.jpeg), so that a patch's mean is not
posterized to whole codes, and the camera's tone curve estimated from the
ColorChecker's grey row (calibration.tone)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from calibration.geometry import MeasurementError
from calibration.jpeg import decode_jpeg, float_decodable
from calibration.photos import read_photo
from calibration.tone import SRGB, ToneCurve, estimate_tone_curve, grey_row_linear

if TYPE_CHECKING:
    from conftest import Cli

SAMPLING = {
    "444": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444,
    "422": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_422,
    "420": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420,
}


def _libjpeg(path: Path) -> np.ndarray:
    """libjpeg's own decode, as R, G, B floats."""
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image is not None
    result: np.ndarray = image[..., ::-1].astype(float)
    return result


def _jpeg(
    path: Path, rgb: np.ndarray, quality: int, sampling: str, progressive: bool = False
) -> Path:
    parameters = [cv2.IMWRITE_JPEG_QUALITY, quality, cv2.IMWRITE_JPEG_SAMPLING_FACTOR]
    parameters += [SAMPLING[sampling], cv2.IMWRITE_JPEG_PROGRESSIVE, int(progressive)]
    assert cv2.imwrite(str(path), np.ascontiguousarray(rgb[..., ::-1]), parameters)
    return path


def _scene(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Flat patches of random colours with a little noise: what a target's
    photograph holds."""
    codes = np.empty((height, width, 3))
    for top in range(0, height, 24):
        for left in range(0, width, 24):
            codes[top : top + 24, left : left + 24] = rng.uniform(5, 250, 3)
    noisy = codes + rng.normal(0.0, rng.uniform(0.0, 1.5), codes.shape)
    result: np.ndarray = np.clip(np.round(noisy), 0, 255).astype(np.uint8)
    return result


@pytest.mark.parametrize("seed", range(12))
def test_the_float_decode_rounds_to_what_libjpeg_decodes(tmp_path: Path, seed: int) -> None:
    # Every chroma subsampling, baseline and progressive, odd sizes.
    rng = np.random.default_rng(seed)
    height, width = int(rng.integers(17, 90)), int(rng.integers(17, 90))
    sampling = ("444", "422", "420")[seed % 3]
    path = _jpeg(
        tmp_path / "p.jpg",
        _scene(rng, height, width),
        int(rng.integers(60, 100)),
        sampling,
        progressive=bool(seed % 2),
    )
    decoded = decode_jpeg(path)
    assert decoded is not None and decoded.shape == (height, width, 3)
    libjpeg = _libjpeg(path)
    difference = np.abs(np.round(decoded.astype(float) * 255) - libjpeg)
    # libjpeg's integer transform and fixed-point colour differ by a code
    # here and there; more only at a sharp colour edge.
    assert (difference <= 1).mean() > 0.95 and difference.max() <= 4


@pytest.mark.parametrize("quality", [75, 95, 98])
def test_a_flat_patch_mean_is_not_posterized(tmp_path: Path, quality: int) -> None:
    # A camera's JPEG removes the noise that dithers a flat patch: the
    # ordinary decode gives one code, the coefficients keep the fraction.
    rng = np.random.default_rng(quality)
    ordinary_errors, float_errors = [], []
    for _ in range(20):
        level = rng.uniform(60, 230, 3)
        noisy = np.clip(level + rng.normal(0.0, 0.4, (64, 64, 3)), 0, 255)
        path = _jpeg(tmp_path / "flat.jpg", np.round(noisy).astype(np.uint8), quality, "420")
        truth = np.round(noisy).mean(axis=(0, 1))
        ordinary = _libjpeg(path).mean(axis=(0, 1))
        decoded = decode_jpeg(path)
        assert decoded is not None
        ordinary_errors.append(np.abs(ordinary - truth))
        float_errors.append(np.abs(decoded.astype(float).mean(axis=(0, 1)) * 255 - truth))
    # At quality 75 the DC step is itself a code: the float decode can only
    # do as well; at 95 and above it does better by about half (the
    # encoder rounded each pixel's YCbCr before the transform, which no
    # decoder undoes).
    ordinary_rms = float(np.sqrt(np.mean(np.square(ordinary_errors))))
    float_rms = float(np.sqrt(np.mean(np.square(float_errors))))
    assert float_rms < (0.7 if quality >= 95 else 1.0) * max(ordinary_rms, 0.05) + 0.02


def test_what_is_not_a_three_component_huffman_jpeg_is_left_to_libjpeg(tmp_path: Path) -> None:
    grey = tmp_path / "grey.jpg"
    assert cv2.imwrite(str(grey), np.full((16, 16), 128, np.uint8))
    assert decode_jpeg(grey) is None


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300))
def test_any_bytes_are_judged_without_an_exception(data: bytes) -> None:
    assert float_decodable(b"\xff\xd8" + data) in (True, False)


def test_a_jpeg_photograph_is_read_through_the_float_decode(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    path = _jpeg(tmp_path / "photo.jpg", _scene(rng, 48, 48), 95, "420")
    linear, encoding = read_photo(path)
    decoded = decode_jpeg(path)
    assert decoded is not None and encoding == "srgb"
    np.testing.assert_array_equal(linear, SRGB.linear(decoded).astype(np.float32))


@settings(max_examples=40, deadline=None)
@given(
    gamma=st.floats(0.8, 1.25),
    contrast=st.floats(-0.3, 0.5),
    exposure=st.floats(0.4, 0.95),
    seed=st.integers(0, 2**16),
)
def test_a_camera_curve_is_recovered_from_the_grey_row(
    gamma: float, contrast: float, exposure: float, seed: int
) -> None:
    # The greys as a camera with that curve photographs them: means
    # within a few tenths of a code. The estimate must linearize the
    # camera's codes everywhere in its range as the true curve does,
    # within what six greys can pin down.
    rng = np.random.default_rng(seed)
    truth = ToneCurve(gamma, contrast)
    balance = rng.uniform(0.85, 1.0, 3)
    codes = truth.encode(exposure * balance * grey_row_linear())
    codes = codes + rng.normal(0.0, 0.2 / 255, codes.shape)
    found = estimate_tone_curve(codes)
    assert found.residual < 1.0
    levels = np.linspace(0.03, 1.0, 50)
    samples = truth.encode(levels)
    relative = found.linear(samples) / truth.linear(samples)
    # Up to one exposure (the camera model absorbs it): flat to 2% from
    # a sixth of the exposure up, to 5% down to the darkest grey, where a
    # curve the greys cannot tell from sRGB may still bend (checked up to
    # the light box's level, a little above the chart's white).
    relative /= np.median(relative)
    within = levels <= 1.2 * exposure
    lit = within & (levels >= exposure / 6)
    dark = within & (levels >= 0.7 * exposure * grey_row_linear().min())
    assert np.abs(relative[lit] - 1).max() < 0.02
    assert np.abs(relative[dark] - 1).max() < 0.05


def test_srgb_is_kept_when_the_greys_cannot_tell_it_from_the_fit() -> None:
    codes = np.round(SRGB.encode(0.72 * grey_row_linear()) * 255) / 255
    assert estimate_tone_curve(codes).is_srgb


def test_the_curve_and_its_inverse_agree() -> None:
    curve = ToneCurve(1.1, -0.4)
    codes = np.linspace(0.0, 1.0, 256)
    np.testing.assert_allclose(curve.encode(curve.linear(codes)), codes, atol=2e-4)
    steps = curve.code_step(curve.linear(codes[10:250]))
    assert (steps > 0).all()


def test_a_session_through_a_cameras_jpegs_meets_the_limits(tmp_path: Path, cli: Cli) -> None:
    # Issue 24's goal for 8-bit JPEGs (verification against the
    # simulator's truth: mean <= 1.0, max <= 3.0 ΔE00), through a camera
    # whose curve is not sRGB, at quality 95; the curve estimated from the
    # chart and written into the profile.
    profile = tmp_path / "p.json"
    result = cli(
        "calibrate",
        "-o",
        str(profile),
        "--photo-format",
        "jpg",
        "--photo-quality",
        "95",
        "--photo-tone",
        "camera",
    )
    assert result.returncode == 0, result.stderr
    record = json.loads(profile.read_text())["calibration"]
    truth = record["simulator_truth_delta_e00"]
    assert truth["calibrated_mean"] <= 1.0 and truth["calibrated_max"] <= 3.0
    assert record["camera_tone_curve"]["curve"] != "sRGB"


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--photo-quality", "80"], "--photo-quality goes with --photo-format jpg"),
        (["--photo-format", "jpg", "--photo-quality", "101"], "a JPEG quality is a whole number"),
        (["--photos", ".", "--photo-tone", "camera"], "--photos reads yours"),
    ],
)
def test_the_simulated_cameras_options_are_checked(
    tmp_path: Path, cli: Cli, arguments: list[str], message: str
) -> None:
    result = cli("calibrate", "-o", str(tmp_path / "p.json"), *arguments)
    assert result.returncode != 0 and message in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "p.json").exists()


def test_changed_bytes_are_read_or_refused_in_one_line(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    # jpeglib's libjpeg only prints some damage (extraneous bytes before
    # a marker) that OpenImageIO's passes: that is refused too, and
    # nothing reaches the terminal. Seeded changes to a photograph's bytes.
    rng = np.random.default_rng(9)
    original = bytearray(_jpeg(tmp_path / "good.jpg", _scene(rng, 48, 64), 90, "420").read_bytes())
    outcomes = {"read": 0, "refused": 0}
    for case in range(60):
        data = bytearray(original)
        for _ in range(int(rng.integers(1, 5))):
            reach = 700 if rng.random() < 0.7 else len(data)
            data[int(rng.integers(2, min(reach, len(data))))] = int(rng.integers(256))
        path = tmp_path / f"case-{case}.jpg"
        path.write_bytes(bytes(data))
        try:
            linear, _ = read_photo(path)
            assert np.isfinite(linear).all()
            outcomes["read"] += 1
        except MeasurementError as error:
            assert "\n" not in str(error) and str(error).startswith(path.name)
            outcomes["refused"] += 1
    assert capfd.readouterr().err == ""
    assert outcomes["read"] and outcomes["refused"]
