"""The render plan's spectral bound: it bounds what a render really shows,
and the plan takes fewer samples only where the bound allows."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from portray import _core
from portray.compiler import compiled_scene
from portray.plan import plan_for, planned_bands, planned_settings
from portray.rendering import RenderSettings, render_compiled
from portray.spectral import BandLayout, SampleLayout, SpectralBands
from portray.spectral_bound import BOUND_DEPTH, FEWER_SAMPLES_BOUND, spectral_error_bound

# The surfaces' colours are filled in by each test: the same scene with every
# surface white gives, pixel by pixel, the unit the bound is stated in.
SCENE = """camera at (0, 300, 900)
target at (0, 50, 0)
ambient intensity 0.1 {ambient}
background {background}
light point intensity 3e5 white at (300, 600, 300)
light point intensity 1e5 {light} at (-400, 300, 400)
object is dull {floor} block at (0, -10, 0) scale (800, 10, 800)
object is shiny smooth {left} sphere at (-150, 100, 0) scale (100, 100, 100)
object is shiny smooth {right} sphere at (150, 100, -100) scale (100, 100, 100)
object is smoothest shiniest light gray sphere at (0, 60, 200) scale (60, 60, 60)
"""
VIVID = {
    "ambient": "light grayish blue",
    "background": "dark grayish blue",
    "light": "light orange",
    "floor": "moderate green",
    "left": "light red",
    "right": "vivid yellow",
}
PALE = {
    "ambient": "white",
    "background": "dark gray",
    "light": "white",
    "floor": "very light grayish red",
    "left": "light gray",
    "right": "white",
}


def compiled(colours: dict[str, str]) -> _core.CompiledScene:
    return _core.compile_text(SCENE.format(**colours), "bound.scn", ".")


def emitters_and_surfaces(scene: _core.CompiledScene) -> tuple[list, list]:
    colours = scene.colors()
    return [*colours["lights"], colours["ambient"], colours["background"]], colours["materials"]


@pytest.mark.parametrize("count", [4, 6, 8])
def test_the_bound_bounds_every_pixel(count: int) -> None:
    scene = compiled(VIVID)
    white = compiled({**VIVID, "floor": "white", "left": "white", "right": "white"})
    exact = dict(width=48, height=48, aa_threshold=None, depth_threshold=0.0, plan=False)
    dense = BandLayout.equal(400)  # 1 nm bands
    reference = render_compiled(scene, RenderSettings(bands=dense, **exact)).xyz
    unit = render_compiled(white, RenderSettings(bands=dense, **exact)).xyz[..., 1]
    layout = SampleLayout.optimised(count)
    found = render_compiled(scene, RenderSettings(bands=layout, **exact)).xyz
    bound = spectral_error_bound(*emitters_and_surfaces(scene), BOUND_DEPTH, layout)
    error = np.abs(found - reference).max(axis=2)
    # float32 images: a few units in the last place on top of the bound.
    assert (error <= bound * unit + 1e-6 * np.maximum(unit, 1.0)).all()
    assert error.max() > 0


def test_white_is_exact_with_every_rule() -> None:
    for count in (4, 6, 8):
        layout = SampleLayout.optimised(count)
        assert spectral_error_bound([(1.0, 1.0, 1.0)], [], 0, layout) < 1e-12
        white = SpectralBands(layout).white_xyz
        assert white == pytest.approx(SpectralBands(BandLayout.equal(400)).white_xyz, abs=1e-9)


def test_the_bound_grows_with_depth() -> None:
    emitters, surfaces = emitters_and_surfaces(compiled(VIVID))
    layout = SampleLayout.optimised(4)
    bounds = [spectral_error_bound(emitters, surfaces, depth, layout) for depth in range(4)]
    assert all(later >= earlier - 1e-12 for earlier, later in itertools.pairwise(bounds))
    assert bounds[-1] > bounds[0]


def test_the_plan_takes_fewer_samples_only_where_proven() -> None:
    pale, vivid = compiled(PALE), compiled(VIVID)
    bands, bound = planned_bands(pale.colors(), RenderSettings())
    assert bands == SampleLayout.optimised(4) and bound is not None
    assert bound <= FEWER_SAMPLES_BOUND
    assert planned_settings(pale, RenderSettings()).bands == SampleLayout.optimised(4)
    assert planned_settings(vivid, RenderSettings()).bands == SampleLayout.optimised(6)
    # Asked for 8: the vivid scene keeps them, spotlit is proven with 6.
    eight = RenderSettings(bands=SampleLayout.optimised(8))
    assert planned_settings(vivid, eight).bands == SampleLayout.optimised(8)
    spotlit = compiled_scene(Path(__file__).parents[2] / "scenes/spotlit.scn")
    assert planned_settings(spotlit, eight).bands == SampleLayout.optimised(6)
    assert planned_settings(spotlit, RenderSettings()).bands == SampleLayout.optimised(6)
    # Equal bands and --no-plan are kept as asked.
    equal = RenderSettings(bands=BandLayout.equal(8))
    assert planned_settings(pale, equal).bands == BandLayout.equal(8)
    unplanned = RenderSettings(plan=False)
    assert planned_settings(pale, unplanned).bands == SampleLayout.optimised(6)
    text = plan_for(pale, RenderSettings()).describe()
    assert "4 optimised spectral samples instead of 6 optimised spectral samples" in text
    vivid_text = plan_for(vivid, RenderSettings()).describe()
    assert "fewer samples would exceed" in vivid_text


def test_fewer_samples_change_the_pale_picture_within_the_bound() -> None:
    pale = compiled(PALE)
    settings = RenderSettings(width=48, height=48, aa_threshold=None, depth_threshold=0.0)
    planned = render_compiled(pale, settings)
    assert planned.settings.bands == SampleLayout.optimised(4)
    dense = render_compiled(
        pale, RenderSettings(**{**settings.__dict__, "bands": BandLayout.equal(400), "plan": False})
    )
    white = compiled({**PALE, "floor": "white", "left": "white"})
    unit = render_compiled(
        white,
        RenderSettings(**{**settings.__dict__, "bands": BandLayout.equal(400), "plan": False}),
    ).xyz[..., 1]
    error = np.abs(planned.xyz - dense.xyz).max(axis=2)
    assert (error <= FEWER_SAMPLES_BOUND * unit + 1e-6 * np.maximum(unit, 1.0)).all()
