"""Table profiles: a device described by a 3-D table of its XYZ (film),
read and written, and inverted by the display pipeline."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import colour
import numpy as np
import pytest

from portray.display import (
    ProfileError,
    TableProfile,
    load_profile,
    parse_profile,
    read_profile,
    write_profile,
)
from portray.display.table import forward
from portray.pictures import Picture


def film_table(size: int) -> tuple[float, ...]:
    """The simulated recorder's projected slide on a code grid, white Y = 1."""
    from recorder.sim.physics import flat_patch_densities
    from recorder.sim.roll import projected_slide

    grid = np.linspace(0, 255, size)
    codes = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), -1).reshape(-1, 3)
    densities = flat_patch_densities(codes)
    xyz, _ = projected_slide(densities[:, None, :])
    xyz = xyz.reshape(-1, 3)
    return tuple(float(v) for v in (xyz / xyz[-1, 1]).ravel())


@pytest.fixture(scope="module")
def film_profile():  # type: ignore[no-untyped-def]
    base = load_profile("film-recorder")
    table = film_table(9)
    white = np.array(table[-3:])
    return TableProfile.from_shaper(
        replace(base, name="film-table", white=(white[0] / white.sum(), white[1] / white.sum())),
        table_size=9,
        table_xyz=table,
    )


def test_table_profiles_round_trip_through_files(film_profile, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    write_profile(tmp_path / "film.json", film_profile)
    assert read_profile(tmp_path / "film.json") == film_profile
    document = json.loads((tmp_path / "film.json").read_text())
    document["table"]["xyz"] = document["table"]["xyz"][:-1]
    with pytest.raises(ProfileError, match=r"table.xyz: expected 2187 finite"):
        parse_profile(json.dumps(document), "bad.json")


def test_forward_interpolation_hits_the_grid(film_profile) -> None:  # type: ignore[no-untyped-def]
    values = np.asarray(film_profile.table_xyz).reshape(9, 9, 9, 3)
    assert forward(np.array([1.0, 0.5, 0.25]), values) == pytest.approx(values[8, 4, 2])
    assert forward(np.array([0.0, 0.0, 0.0]), values) == pytest.approx(values[0, 0, 0])


def test_codes_survive_the_table_both_ways(film_profile) -> None:  # type: ignore[no-untyped-def]
    """Codes shown by the device, measured as XYZ, encoded again: the same
    colour (where film's toe makes codes indistinguishable, the same XYZ)."""
    random = np.random.default_rng(1)
    codes = random.integers(40, 256, (300, 3)).astype(np.uint8)
    picture = Picture(codes=codes, bits=8, profile=film_profile)
    xyz, white = picture.to_xyz()
    from portray.display import xyz_to_device_codes

    again = xyz_to_device_codes(xyz, film_profile, white)
    shown = Picture(codes=again, bits=8, profile=film_profile).to_xyz()[0]
    white_xy = white[:2] / white.sum()
    delta = colour.delta_E(
        colour.XYZ_to_Lab(shown, illuminant=white_xy),
        colour.XYZ_to_Lab(xyz, illuminant=white_xy),
        method="CIE 2000",
    )
    assert np.percentile(delta, 95) < 0.6 and delta.max() < 2.5, (delta.mean(), delta.max())


@pytest.mark.parametrize("name", ["film-table", "film-recorder-vision3"])
def test_colours_outside_the_table_keep_their_hue(film_profile, name: str) -> None:  # type: ignore[no-untyped-def]
    """Seeded saturated colours, most outside the film's gamut: with the
    default gamut method each is shown as a less saturated colour of its
    own hue and lightness (the grey of its luminance mixed back in), and
    every code is a code; ``clip`` ends on the nearest boundary colour,
    whose hue may be far off."""
    from portray.display import DisplayOptions, xyz_to_device_codes

    profile = film_profile if name == "film-table" else load_profile(name)
    random = np.random.default_rng(11)
    lightness = random.uniform(35, 85, 400)
    hue = random.uniform(0, 2 * np.pi, 400)
    chroma = random.uniform(40, 110, 400)
    white = profile.white_xyz
    white_xy = white[:2] / white.sum()
    lab = np.stack([lightness, chroma * np.cos(hue), chroma * np.sin(hue)], -1)
    xyz = np.maximum(colour.Lab_to_XYZ(lab, illuminant=white_xy), 0.0)
    codes = xyz_to_device_codes(xyz, profile, white)
    assert codes.dtype == np.uint8 and codes.shape == xyz.shape
    black = np.asarray(profile.values()[0, 0, 0])
    shown = (profile.shown_xyz(codes / 255.0) - black) / (1.0 - black[1])
    shown_lab = colour.XYZ_to_Lab(shown, illuminant=white_xy)
    outside = (
        np.cbrt(np.maximum(profile.shown_xyz(codes / 255.0), 0))
        - np.cbrt(black + (1 - black[1]) * xyz)
    ) ** 2
    moved = outside.sum(axis=1) > 1e-5
    assert moved.mean() > 0.3, "most colours lie outside the gamut"
    kept = shown_lab[moved]
    turned = np.angle(np.exp(1j * (np.arctan2(kept[:, 2], kept[:, 1]) - hue[moved])))
    saturated = np.hypot(kept[:, 1], kept[:, 2]) > 8
    assert np.percentile(np.abs(turned[saturated]), 90) < np.radians(12), np.degrees(
        np.abs(turned[saturated])
    ).max()
    assert np.percentile(np.abs(kept[:, 0] - lightness[moved]), 90) < 6
    clipped = xyz_to_device_codes(xyz, profile, white, DisplayOptions(gamut="clip"))
    assert not np.array_equal(clipped, codes)
