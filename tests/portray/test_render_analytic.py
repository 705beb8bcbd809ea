"""Renders with known answers: coverage of a sphere, a furnace-style
Lambertian plane, inverse-square fall-off, fog, shadows and fill lights."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import portray
from portray.rendering import RenderSettings, render_text

SCENES = Path(__file__).resolve().parents[2] / "scenes"
NO_AA = RenderSettings(width=64, height=64, aa_threshold=None)
FLAT = portray.spectral.BandLayout.equal(8)


def luminance(text: str, settings: RenderSettings = NO_AA) -> np.ndarray:
    return render_text(text, settings).xyz[..., 1].astype(float)


def over_a_floor(camera: str, ambient: float, *statements: str, floor: int = 5000) -> str:
    """A scene seen from ``camera`` looking at the origin, with ambient
    light ``ambient`` and ``statements``, over a white floor ``floor``
    wide whose top is at y = 0."""
    return (
        f"camera at {camera} target at (0, 0, 0) ambient intensity {ambient} white "
        + " ".join(statements)
        + f" object is white block at (0, -1, 0) scale ({floor}, 1, {floor})"
    )


def test_sphere_covers_its_exact_disc() -> None:
    # A sphere of radius r seen from distance d subtends asin(r / d); on a
    # 36 mm film behind a 50 mm lens its image radius is f tan(asin(r/d)).
    width, distance, radius = 256, 1000.0, 60.0
    text = (
        f"camera at (0, 0, {distance}) ambient intensity 1 white background black "
        f"object is white sphere at (0, 0, 0) scale ({radius}, {radius}, {radius})"
    )
    settings = RenderSettings(width=width, height=width, aa_threshold=0.0, aa_depth=3)
    y = luminance(text, settings)
    radius_pixels = 50 * math.tan(math.asin(radius / distance)) * width / 36
    assert y.sum() == pytest.approx(math.pi * radius_pixels**2, rel=2e-3)
    assert y.max() == pytest.approx(1.0, abs=1e-6)


def test_lambertian_plane_under_a_unit_beam_has_y_one() -> None:
    beam = "light beam intensity 1 white at (0, 10, 0) toward (0, 0, 0)"
    y = luminance(over_a_floor("(300, 1000, 800)", 0, beam))
    assert np.allclose(y, 1.0, atol=1e-6)


def test_ambient_is_scaled_by_kd() -> None:
    for word, diffuse in [("dullest", 1.0), ("dull", 0.6), ("shiny", 0.4)]:
        text = (
            "camera at (0, 0, 100) ambient intensity 0.5 white "
            f"object is rough {word} white block at (0, 0, 0) scale (1000, 1000, 1)"
        )
        assert np.allclose(luminance(text), 0.5 * diffuse, atol=1e-6)


def test_inverse_square_fall_off() -> None:
    def at_foot(height: float) -> float:
        light = f"light point intensity 100 white at (0, {height}, 0)"
        text = over_a_floor("(0, 50, 1)", 0, light, floor=1000)
        y = luminance(text, RenderSettings(width=33, height=33, aa_threshold=None))
        return float(y[16, 16])

    near, far = at_foot(10.0), at_foot(20.0)
    # The centre pixel's ray meets the floor near the foot of the light.
    assert near == pytest.approx(100 / 10**2, rel=1e-3)
    assert near / far == pytest.approx(4.0, rel=2e-3)


@pytest.mark.parametrize("background", ["black", "white"])
def test_fog_halves_contrast_at_its_distance(background: str) -> None:
    text = (
        f"camera at (0, 0, 1000) background {background} fog 1000 ambient intensity 1 white "
        "object is white block at (0, 0, -1) scale (100000, 100000, 1)"
    )
    y = luminance(text, RenderSettings(width=3, height=3, aa_threshold=None))
    expected = 0.5 if background == "black" else 1.0
    assert y[1, 1] == pytest.approx(expected, abs=1e-9)


def test_shadow_and_fill_light() -> None:
    sphere = "object is white sphere at (0, 300, 0) scale (100, 100, 100)"
    # Light at 45 degrees casts the shadow 300 units to -x, beside the sphere.
    lit = "light beam intensity 1 white at (1, 1, 0) toward (0, 0, 0)"
    filled = "light fill beam intensity 1 white at (1, 1, 0) toward (0, 0, 0)"
    settings = RenderSettings(width=65, height=65, aa_threshold=None)
    shadowed = luminance(over_a_floor("(0, 2000, 10)", 0.1, sphere, lit), settings)
    unshadowed = luminance(over_a_floor("(0, 2000, 10)", 0.1, sphere, filled), settings)
    row, column = 32, 19
    lit_floor = 0.1 + math.cos(math.pi / 4)
    assert shadowed[row, column] == pytest.approx(0.1, abs=1e-6)
    assert unshadowed[row, column] == pytest.approx(lit_floor, abs=1e-6)
    assert shadowed[0, 0] == pytest.approx(lit_floor, abs=1e-6)


def test_spot_light_is_dark_outside_its_cone() -> None:
    spot = "light spot(1, 10) intensity 1e6 white at (0, 1000, 0) toward (0, 0, 0)"
    text = over_a_floor("(0, 1000, 1)", 0, spot)
    y = luminance(text, RenderSettings(width=65, height=65, aa_threshold=None))
    assert y[32, 32] == pytest.approx(1e6 / 1000**2, rel=1e-3)
    assert y[0, 0] == 0.0 and y[32, 0] == 0.0


def test_output_is_finite_everywhere() -> None:
    for path in ["glass8", "everything", "spotlit"]:
        result = portray.render(SCENES / f"{path}.scn", RenderSettings(width=48, height=48))
        assert np.isfinite(result.xyz).all()
        assert result.counters["non_finite_samples"] == 0
