"""Display transforms: matrices against colour-science, the white, gamut
and highlight mapping, transfer curves, and profile files."""

from __future__ import annotations

import json
from pathlib import Path

import colour
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from portray.display import (
    EQUAL_ENERGY_WHITE,
    DisplayOptions,
    ProfileError,
    load_profile,
    parse_profile,
    read_profile,
    shipped_profiles,
    write_profile,
    xyz_to_device_codes,
    xyz_to_device_linear,
)
from portray.display.colorimetry import (
    bradford_adaptation,
)
from portray.display.gamut import desaturate_highlights, desaturate_into_triangle, map_gamut
from portray.display.transfer import Transfer, decode, encode
from portray.pictures import Picture

PROFILES = ["srgb", "comtal-crt", "film-recorder"]


def xy_of(xyz: np.ndarray) -> np.ndarray:
    return xyz[..., :2] / xyz.sum(axis=-1, keepdims=True)


def test_the_three_profiles_ship() -> None:
    assert set(PROFILES) <= set(shipped_profiles())
    assert load_profile("film-recorder").placeholder
    assert not load_profile("srgb").placeholder


def test_srgb_matrix_is_colour_sciences() -> None:
    space = colour.RGB_COLOURSPACES["sRGB"]
    ours = load_profile("srgb").rgb_to_xyz_matrix()
    derived = colour.normalised_primary_matrix(space.primaries, space.whitepoint)
    assert ours == pytest.approx(derived, abs=1e-12)
    # The standard's own matrix is this one rounded to four digits.
    assert ours == pytest.approx(space.matrix_RGB_to_XYZ, abs=5e-5)


@pytest.mark.parametrize("target", ["D65", "A", "D50", "C"])
def test_bradford_is_colour_sciences(target: str) -> None:
    illuminants = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]
    white = colour.xy_to_XYZ(illuminants[target])
    theirs = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        EQUAL_ENERGY_WHITE, white, transform="Bradford"
    )
    assert bradford_adaptation(EQUAL_ENERGY_WHITE, white) == pytest.approx(theirs, abs=1e-12)


def test_xyz_to_srgb_matches_colour_science() -> None:
    # colour.XYZ_to_RGB with Bradford adaptation from illuminant E.
    random = np.random.default_rng(5)
    xyz = random.uniform(0.05, 0.9, (50, 3))
    theirs = colour.XYZ_to_RGB(
        xyz,
        "sRGB",
        illuminant=np.array([1 / 3, 1 / 3]),
        chromatic_adaptation_transform="Bradford",
        apply_cctf_encoding=False,
    )
    ours = xyz @ load_profile("srgb").xyz_to_device_matrix(EQUAL_ENERGY_WHITE).T
    # colour-science uses the standard's four-digit matrix.
    assert ours == pytest.approx(theirs, abs=5e-4)


def test_comtal_primaries_come_from_the_crt_spectra() -> None:
    spectra = colour.characterisation.MSDS_DISPLAY_PRIMARIES["Typical CRT Brainard 1997"]
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    grid = np.arange(380.0, 781.0)
    observer = np.stack([np.interp(grid, cmfs.wavelengths, cmfs.values[:, i]) for i in range(3)])
    profile = load_profile("comtal-crt")
    totals = []
    for channel, primary in enumerate(profile.primaries):
        emission = np.interp(grid, spectra.wavelengths, spectra.values[:, channel], left=0, right=0)
        xyz = observer @ emission
        totals.append(xyz)
        assert primary == pytest.approx(tuple(xy_of(xyz)), abs=1e-6)
    assert profile.white == pytest.approx(tuple(xy_of(sum(totals))), abs=1e-6)


@pytest.mark.parametrize("name", PROFILES)
def test_scene_white_is_device_white(name: str) -> None:
    profile = load_profile(name)
    linear = xyz_to_device_linear(EQUAL_ENERGY_WHITE, profile)
    assert linear == pytest.approx([1.0, 1.0, 1.0], abs=1e-12)
    codes = xyz_to_device_codes(np.array([EQUAL_ENERGY_WHITE]), profile)
    assert codes.tolist() == [[255, 255, 255]]
    black = xyz_to_device_codes(np.zeros((1, 3)), profile)
    assert black.tolist() == [[0, 0, 0]]


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(PROFILES),
    seed=st.integers(0, 2**32 - 1),
    bits=st.sampled_from([8, 16]),
)
def test_device_codes_round_trip(name: str, seed: int, bits: int) -> None:
    """Codes decoded to XYZ and encoded again come back exactly."""
    profile = load_profile(name)
    codes = np.random.default_rng(seed).integers(0, 1 << bits, (40, 3))
    codes = codes.astype(np.uint8 if bits == 8 else np.uint16)
    xyz, white = Picture(codes=codes, bits=bits, profile=profile).to_xyz()
    again = xyz_to_device_codes(xyz, profile, white, bits=bits)
    assert np.array_equal(again, codes)


rgb_values = st.tuples(*[st.floats(-0.8, 1.6, allow_nan=False)] * 3)


@settings(max_examples=300, deadline=None)
@given(rgb=rgb_values, name=st.sampled_from(PROFILES))
@example(rgb=(0.0, 0.0, 5e-324), name="srgb")  # its luminance underflows to 0
def test_gamut_mapping_keeps_luminance_and_hue(rgb: tuple[float, float, float], name: str) -> None:
    profile = load_profile(name)
    matrix = profile.rgb_to_xyz_matrix()
    weights = matrix[1]
    source = np.array(rgb)
    luminance = source @ weights
    mapped = desaturate_into_triangle(source, weights)
    assert np.all(mapped >= 0)
    if np.all(source >= 0):
        assert np.array_equal(mapped, source), "in-gamut colours are untouched"
        return
    if luminance <= 0:
        assert np.array_equal(mapped, np.zeros(3))
        return
    assert mapped @ weights == pytest.approx(luminance, rel=1e-9, abs=1e-12)
    if not np.all(matrix @ source > 0):
        return  # not a real colour: it has no chromaticity to keep
    # The chromaticity moved along the line toward white, not past it,
    # so the dominant wavelength is kept.
    white = xy_of(matrix @ np.ones(3))
    before, after = xy_of(matrix @ source), xy_of(matrix @ mapped)
    toward, moved = before - white, after - white
    cross = toward[0] * moved[1] - toward[1] * moved[0]
    assert abs(cross) <= 1e-9 * max(1.0, float(np.linalg.norm(toward)) ** 2)
    if np.linalg.norm(moved) > 1e-9:
        assert float(np.dot(toward, moved)) > 0
        assert np.linalg.norm(moved) <= np.linalg.norm(toward) + 1e-12
    assert min(mapped) == pytest.approx(0.0, abs=1e-12), "it stops at the triangle's edge"


@settings(max_examples=300, deadline=None)
@given(rgb=st.tuples(*[st.floats(0.0, 3.0, allow_nan=False)] * 3), name=st.sampled_from(PROFILES))
def test_highlights_burn_toward_white(rgb: tuple[float, float, float], name: str) -> None:
    profile = load_profile(name)
    weights = profile.rgb_to_xyz_matrix()[1]
    source = np.array(rgb)
    mapped = desaturate_highlights(source, weights)
    assert np.all(mapped <= 1.0) and np.all(mapped >= 0.0)
    if np.all(source <= 1.0):
        assert np.array_equal(mapped, source)
    elif source @ weights >= 1.0:
        assert np.array_equal(mapped, np.ones(3))
    else:
        assert mapped @ weights == pytest.approx(source @ weights, rel=1e-9)
        # Mixed with the grey of the same luminance: mapped - Y is source - Y
        # scaled by one factor in [0, 1], which keeps the chromaticity's line.
        grey = source @ weights
        deviation = source - grey
        factor = (mapped - grey)[np.argmax(np.abs(deviation))] / deviation[
            np.argmax(np.abs(deviation))
        ]
        assert 0.0 <= factor <= 1.0
        assert mapped - grey == pytest.approx(factor * deviation, abs=1e-9)


def test_clipping_options() -> None:
    weights = load_profile("srgb").rgb_to_xyz_matrix()[1]
    rgb = np.array([[1.5, 0.5, -0.2]])
    assert map_gamut(rgb, weights, "clip", "clip").tolist() == [[1.0, 0.5, 0.0]]
    scaled = map_gamut(rgb, weights, "clip", "scale")
    assert scaled[0] == pytest.approx([1.0, 0.5 / 1.5, 0.0])
    with pytest.raises(ValueError, match="expected one of"):
        map_gamut(rgb, weights, "squash", "clip")
    mapped = xyz_to_device_linear(
        np.array([[0.2, 0.9, 0.1]]), load_profile("srgb"), options=DisplayOptions()
    )
    assert np.all((mapped >= 0) & (mapped <= 1))


@pytest.mark.parametrize(
    "transfer",
    [
        Transfer("srgb"),
        Transfer("gamma", gamma=2.5),
        Transfer("table", table=(0.0, 0.02, 0.2, 0.55, 1.0)),
    ],
)
def test_transfer_encoding_inverts_the_curve(transfer: Transfer) -> None:
    light = np.linspace(0.0, 1.0, 1001)
    assert decode(encode(light, transfer), transfer) == pytest.approx(light, abs=1e-12)
    codes = np.linspace(0.0, 1.0, 256)
    assert np.all(np.diff(decode(codes, transfer)) > 0)


def test_srgb_transfer_is_colour_sciences() -> None:
    light = np.linspace(0.0, 1.0, 101)
    assert encode(light, Transfer("srgb")) == pytest.approx(
        colour.models.eotf_inverse_sRGB(light), abs=1e-12
    )


def test_profiles_round_trip_through_files(tmp_path: Path) -> None:
    for name in PROFILES:
        path = tmp_path / f"{name}.json"
        write_profile(path, load_profile(name))
        assert read_profile(path) == load_profile(name)
    table = load_profile("srgb")
    per_channel = json.loads((tmp_path / "srgb.json").read_text())
    per_channel["transfer"] = {
        "red": {"kind": "gamma", "gamma": 2.2},
        "green": {"kind": "table", "table": [0, 0.3, 1]},
        "blue": {"kind": "srgb"},
    }
    profile = parse_profile(json.dumps(per_channel), "x")
    assert [t.kind for t in profile.transfers] == ["gamma", "table", "srgb"]
    write_profile(tmp_path / "mixed.json", profile)
    assert read_profile(tmp_path / "mixed.json") == profile
    assert table.name == "srgb"


def _srgb_document() -> dict[str, object]:
    document: dict[str, object] = load_profile("srgb").to_json()
    return document


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"gamma": 2.2}, "gamma: unknown field"),
        ({"version": 2}, "version: this portray reads version 1"),
        ({"format": "icc"}, "format: expected 'portray-display-profile'"),
        ({"white": [0.9, 0.3]}, "white: [0.9, 0.3] is not a chromaticity"),
        ({"primaries": {"red": [0.1, 0.1], "green": [0.2, 0.2], "blue": [0.3, 0.3]}}, "primaries"),
        ({"transfer": {"kind": "table", "table": [0, 0.5, 0.4, 1]}}, "strictly increasing"),
        ({"transfer": {"kind": "gamma", "gamma": 0}}, "transfer.gamma"),
        ({"transfer": {"kind": "log"}}, "transfer.kind: expected gamma, srgb or table"),
        ({"black_level": 1.5}, "black_level: expected a value in [0, 1)"),
        ({"bits": 7}, "bits: expected 8, 10, 12 or 16"),
        ({"name": ""}, "name: expected a non-empty string"),
    ],
)
def test_bad_profiles_say_what_is_wrong(change: dict[str, object], words: str) -> None:
    document = {**_srgb_document(), **change}
    with pytest.raises(ProfileError) as caught:
        parse_profile(json.dumps(document), "p.json")
    assert str(caught.value).startswith("p.json: ")
    assert words in str(caught.value)


def test_malformed_json_names_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{\n  "format": "portray-display-profile",\n  "version": 1,,\n}\n')
    with pytest.raises(ProfileError, match=r"broken.json:3:\d+: not valid JSON"):
        read_profile(path)
    with pytest.raises(ProfileError, match="no such profile"):
        load_profile("no-such-display")


def test_spectra_define_primaries_and_white() -> None:
    wavelengths = np.arange(380.0, 781.0, 5.0)

    def line(peak: float) -> list[float]:
        return [float(v) for v in np.maximum(0.0, 1.0 - np.abs(wavelengths - peak) / 5.0)]

    document = {
        **_srgb_document(),
        "primary_spectra": {
            "wavelengths_nm": [float(w) for w in wavelengths],
            "red": line(610.0),
            "green": line(550.0),
            "blue": line(450.0),
        },
    }
    del document["primaries"], document["white"]
    profile = parse_profile(json.dumps(document), "narrow.json")
    for primary, peak in zip(profile.primaries, (610.0, 550.0, 450.0), strict=True):
        expected = colour.XYZ_to_xy(colour.wavelength_to_XYZ(peak))
        assert primary == pytest.approx(tuple(expected), abs=0.01)
