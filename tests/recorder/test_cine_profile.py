"""The camera backs' display profile: pictures shot on VISION3 and printed
keep their greys neutral (they printed mauve through Kodachrome's profile),
and colours come out nearer than before. Measured through the simulator's
laboratory (recorder.sim.lab), the film a shoot on a camera back develops."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from portray.display import load_profile, xyz_to_device_codes
from recorder.films import FILMS
from recorder.sim.lab import flat_patch_xyz

D65 = np.array([0.95047, 1.0, 1.08883])


def chart_xyz() -> np.ndarray:
    """The ColorChecker's 24 patches (greys last), adapted to D65."""
    chart = colour.CCS_COLOURCHECKERS["ColorChecker24 - After November 2014"]
    xyz = colour.xyY_to_XYZ(np.array(list(chart.data.values())))
    adapted: np.ndarray = colour.chromatic_adaptation(xyz, colour.xy_to_XYZ(chart.illuminant), D65)
    return adapted


def printed_delta_e(profile: str, film: str = "V16") -> np.ndarray:
    """CIEDE2000 of each patch as the print shows it (the eye adapted to the
    print's white) against the patch (adapted to D65)."""
    xyz = chart_xyz()
    codes = xyz_to_device_codes(xyz[None], load_profile(profile), D65, bits=8)[0]
    white = flat_patch_xyz(np.full((1, 3), 255.0), film)[0]
    shown = flat_patch_xyz(codes.astype(float), film) / white[1]
    got = colour.XYZ_to_Lab(shown, colour.XYZ_to_xy(white))
    wanted = colour.XYZ_to_Lab(xyz, colour.XYZ_to_xy(D65))
    result: np.ndarray = colour.delta_E(wanted, got, method="CIE 2000")
    return result


@pytest.mark.parametrize("film", ["V16", "V35"])
def test_greys_print_neutral_on_the_camera_backs_film(film: str) -> None:
    assert FILMS[film].profile == "film-recorder-vision3"
    greys = printed_delta_e(FILMS[film].profile, film)[18:]
    assert greys.mean() < 1.0 and greys.max() < 1.5, greys.round(2)
    # Kodachrome's profile, used before, printed them mauve.
    assert printed_delta_e("film-recorder", film)[18:].mean() > 10


def test_colours_print_near_the_scene() -> None:
    """The chart's colours within the print's gamut (all but the most
    saturated) come out about 1 ΔE00 off; Kodachrome's profile: 23."""
    colours = printed_delta_e("film-recorder-vision3")[:18]
    assert colours.mean() < 2.0 and colours.max() < 4.0, colours.round(2)
    assert printed_delta_e("film-recorder")[:18].mean() > 15


def test_the_table_follows_the_film_between_its_grid_points() -> None:
    """Trilinear interpolation of the 17^3 table against the laboratory at
    random codes: within 1.5% of the white."""
    profile = load_profile("film-recorder-vision3")
    codes = np.random.default_rng(23).uniform(0, 255, (500, 3))
    white = flat_patch_xyz(np.full((1, 3), 255.0), "V16")[0]
    shown = flat_patch_xyz(codes, "V16") / white[1]
    assert np.abs(profile.shown_xyz(codes / 255.0) - shown).max() < 0.015
