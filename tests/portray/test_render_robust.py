"""Renders that once broke: odd band counts, deep ray trees, huge objects
far away, cameras on surfaces, lights too bright for float32."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from portray.compiler import compiled_scene
from portray.rendering import RenderSettings, render_compiled, render_text
from portray.spectral import BandLayout

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.mark.parametrize("bands", [1, 2, 5, 28, 40, 199, 200, 256, 401, 512])
def test_any_band_count_renders(bands: int) -> None:
    compiled = compiled_scene(SCENES / "glass8.scn")
    settings = RenderSettings(width=12, height=12, bands=BandLayout.equal(bands), aa_threshold=None)
    result = render_compiled(compiled, settings)
    assert np.isfinite(result.xyz).all() and result.xyz.min() >= 0
    # A light gray background is neutral, 0.8 of white, whatever the bands.
    gray = render_text("background light gray", settings)
    assert gray.xyz[0, 0] == pytest.approx(0.8 * gray.white, rel=1e-6)


TRAP = (
    "camera at (0, 0, 0) target at (1, 1.1, 1.2) ambient intensity 0.5 white "
    "light point intensity 1 white at (0.3, 0.2, 0.1) "
    "object is smoothest shiniest trans(1e30, 1.5) white block at (0, 0, 0) scale (1, 1, 1)"
)


@pytest.mark.parametrize("bands", [8, 512])
def test_deepest_ray_trees_do_not_overflow_the_stack(bands: int) -> None:
    settings = RenderSettings(
        width=4,
        height=4,
        bands=BandLayout.equal(bands),
        aa_threshold=None,
        max_depth=256,
        depth_threshold=0.0,
    )
    result = render_text(TRAP, settings)
    assert np.isfinite(result.xyz).all()
    assert result.counters["reflection_rays"] > 16 * 200


def test_depth_limit_is_bounded() -> None:
    with pytest.raises(ValueError, match="depth limit must be 0 to 256"):
        RenderSettings(max_depth=257)


def test_a_huge_object_elsewhere_changes_nothing_here() -> None:
    # A black, unlit block of size 1e10 far behind the camera looks exactly
    # like the black background in reflections; with scene-wide epsilons its
    # size used to change how the glass itself was traced.
    text = (SCENES / "glass8.scn").read_text().replace("Background light gray", "Background black")
    hidden = text + "\nObject is black block at (0, 0, 3e10) scale (1e10, 1e10, 1e10)\n"
    settings = RenderSettings(width=96, height=96)
    plain, with_hidden = render_text(text, settings), render_text(hidden, settings)
    assert with_hidden.counters["refraction_rays"] == plain.counters["refraction_rays"]
    assert np.abs(plain.xyz - with_hidden.xyz).max() < 1e-4


def test_shadows_and_views_agree_through_a_partly_transparent_slab() -> None:
    # The camera sits between the slab and the floor and sees the floor lit
    # only through the slab: K_S (1 - F) at each of its two surfaces, as a
    # viewing ray through the slab would be weighted.
    fresnel = ((1.5 - 1) / (1.5 + 1)) ** 2
    for words, specular in [("dullest", 0.0), ("dull", 0.4), ("shiniest", 1.0)]:
        text = (
            "camera at (0, 25, 0) target at (0, 0, 0.001) ambient intensity 0 white "
            "light beam intensity 1 white at (0, 1, 0) toward (0, 0, 0) "
            "object is white block at (0, -1, 0) scale (5000, 1, 5000) "
            f"object is rough {words} trans(1e12, 1.5) white block at (0, 50, 0) "
            "scale (5000, 1, 5000)"
        )
        y = render_text(text, RenderSettings(width=3, height=3, aa_threshold=None)).xyz[1, 1, 1]
        assert y == pytest.approx((specular * (1 - fresnel)) ** 2, abs=1e-6), words


def test_a_camera_on_a_transparent_surface_is_inside_or_outside_not_neither() -> None:
    def centre(height: float) -> np.ndarray:
        text = (
            f"camera at (0, {height}, 0) target at (0, -1000, 1) ambient intensity 1 white "
            "object is smoothest shiniest trans(50, 1.5) white block at (0, 0, 0) "
            "scale (100, 100, 100) "
            "object is red block at (0, -300, 0) scale (1000, 10, 1000)"
        )
        return render_text(text, RenderSettings(width=5, height=5, aa_threshold=None)).xyz[2, 2]

    on, inside = centre(100.0), centre(99.9999)
    assert on == pytest.approx(inside, rel=1e-3)


def test_lights_too_bright_for_float32_saturate_and_are_counted() -> None:
    # The brightest intensity allowed (3.4e38), in a highlight: beyond float32.
    text = (
        "camera at (0, 0, 10) light beam intensity 3.4e38 white at (0, 0, 1) toward (0, 0, 0) "
        "object is shiny white sphere at (0, 0, 0)"
    )
    result = render_text(text, RenderSettings(width=9, height=9, aa_threshold=None))
    assert np.isfinite(result.xyz).all()
    assert result.counters["saturated_samples"] > 0
    assert result.xyz.max() == np.float32(np.finfo(np.float32).max)
