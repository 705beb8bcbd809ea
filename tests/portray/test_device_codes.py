"""Device codes from ``portray._core.device_codes`` are the numpy
pipeline's (matrix, gamut mapping, inverse curve, rounding) bit for bit,
for every shipped profile, gamut option, code depth and input precision."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from portray.display import DisplayOptions, load_profile, quantize, xyz_to_device_codes
from portray.display.pipeline import xyz_to_device_linear
from portray.display.transfer import Transfer, code_thresholds, encode, encode_channels

PROFILES = ["srgb", "comtal-crt", "film-recorder"]
OPTIONS = [
    DisplayOptions(gamut, highlights)
    for gamut in ("desaturate", "clip")
    for highlights in ("desaturate", "scale", "clip")
]


def numpy_codes(
    xyz: np.ndarray, name: str, white: np.ndarray, options: DisplayOptions, bits: int = 8
) -> np.ndarray:
    profile = load_profile(name)
    linear = xyz_to_device_linear(xyz, profile, white, options)
    return quantize(encode_channels(linear, profile.transfers), bits)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    name=st.sampled_from(PROFILES),
    options=st.sampled_from(OPTIONS),
    single=st.booleans(),
    bits=st.sampled_from([8, 10, 12, 16]),
)
def test_the_codes_are_the_numpy_pipelines(
    seed: int, name: str, options: DisplayOptions, single: bool, bits: int
) -> None:
    # Colours dark, ordinary and far too bright, inside and outside the
    # gamut, with a scene white of the render's own or another.
    random = np.random.default_rng(seed)
    xyz = random.normal(0.4, 0.6, (5000, 3)) * random.choice([1e-4, 0.1, 1.0, 30.0], (5000, 1))
    xyz = xyz.astype(np.float32 if single else np.float64)
    white = random.choice([np.ones(3), np.array([0.9505, 1.0, 1.089])])
    with np.errstate(invalid="ignore"):
        expected = numpy_codes(xyz, name, white, options, bits)
    got = xyz_to_device_codes(xyz, load_profile(name), white, options, bits)
    assert got.dtype == (np.uint8 if bits == 8 else np.uint16) and got.shape == xyz.shape
    np.testing.assert_array_equal(got, expected)


def test_unrepresentable_values_and_a_picture_keep_their_codes() -> None:
    xyz = np.array(
        [[np.nan, 0.5, 0.5], [np.inf, 1.0, 1.0], [-np.inf, 0.0, 0.2], [3e38, 3e38, 3e38], [0, 0, 0]]
    )
    for name in PROFILES:
        with np.errstate(invalid="ignore"):
            expected = numpy_codes(xyz, name, np.ones(3), DisplayOptions())
        got = xyz_to_device_codes(xyz, load_profile(name))
        np.testing.assert_array_equal(got, expected)
    picture = np.random.default_rng(5).random((7, 11, 3), dtype=np.float32)
    assert xyz_to_device_codes(picture, load_profile("srgb")).shape == (7, 11, 3)


@pytest.mark.parametrize("bits", [8, 16])
@pytest.mark.parametrize(
    "transfer",
    [
        Transfer("srgb"),
        Transfer("gamma", gamma=2.5),
        Transfer("table", table=(0.0, 0.01, 0.3, 1.0)),
    ],
)
def test_each_code_begins_at_its_threshold(transfer: Transfer, bits: int) -> None:
    top = (1 << bits) - 1
    thresholds = code_thresholds(transfer, bits)
    assert thresholds.shape == (top,) and np.all(np.diff(thresholds) >= 0)
    below = np.nextafter(thresholds, -1.0)
    direct = np.round(
        np.clip(encode(np.concatenate([thresholds, below]), transfer), 0.0, 1.0) * top
    )
    np.testing.assert_array_equal(direct[:top], np.arange(1, top + 1))
    np.testing.assert_array_equal(direct[top:], np.arange(0, top))


def test_a_bad_gamut_method_is_refused() -> None:
    with pytest.raises(ValueError, match="gamut method 'vivid'"):
        xyz_to_device_codes(np.ones((1, 3)), load_profile("srgb"), options=DisplayOptions("vivid"))
