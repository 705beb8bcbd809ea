"""The render plan: what it finds needed and skipped, the one decision it
takes for the whole scene (one band when every spectrum is flat) within
its declared bound, and the skips the core counts."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

import portray
from portray.compiler import compiled_scene
from portray.plan import SINGLE_BAND_BOUND, plan_for
from portray.rendering import RenderSettings, render_compiled

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"
# Every colour grey; bench/render_plan.py times it.
GREY = (Path(__file__).parent / "grey.scn").read_text()


def _needed(plan: object) -> dict[str, bool]:
    return {item.what: item.needed for item in plan.items}  # type: ignore[attr-defined]


def test_the_plan_finds_what_each_scene_needs() -> None:
    settings = RenderSettings(width=64, height=64)
    glass = _needed(plan_for(compiled_scene(SCENES / "glass8.scn"), settings))
    assert glass["refraction rays"] and glass["mirror rays"] and not glass["fog"]
    assert glass["spectral samples"] and not glass["spot cones"]
    spotlit = _needed(plan_for(compiled_scene(SCENES / "spotlit.scn"), settings))
    assert spotlit["fog"] and spotlit["spot cones"] and not spotlit["refraction rays"]
    assert not spotlit["mirror rays"]
    grey = plan_for(portray._core.compile_text(GREY, "grey.scn", "."), settings)
    assert grey.single_band and not _needed(grey)["spectral samples"]
    assert grey.applied().bands.count == 1


def test_one_band_for_a_grey_scene_changes_nothing_beyond_its_bound() -> None:
    import colour

    compiled = portray._core.compile_text(GREY, "grey.scn", ".")
    planned = render_compiled(compiled, RenderSettings(width=96, height=96))
    full = render_compiled(compiled, RenderSettings(width=96, height=96, plan=False))
    assert planned.settings.bands.count == 1 and full.settings.bands.count == 6
    lab = [
        colour.XYZ_to_Lab(r.xyz / r.white[1], colour.XYZ_to_xy(r.white)) for r in (planned, full)
    ]
    assert float(np.max(colour.delta_E(lab[0], lab[1], method="CIE 2000"))) < SINGLE_BAND_BOUND
    # A coloured scene keeps its samples.
    coloured = render_compiled(compiled_scene(SCENES / "glass8.scn"), RenderSettings(16, 16))
    assert coloured.settings.bands.count == 6


def test_the_core_counts_the_shadow_rays_it_does_not_need() -> None:
    result = render_compiled(
        compiled_scene(SCENES / "spotlit.scn"), RenderSettings(width=64, height=64)
    )
    counters = result.counters
    # spotlit has two spots (points outside their cones skip them) and a fill light.
    assert counters["lights_outside_cone"] > 0
    assert counters["fill_unshadowed"] > 0
    assert counters["lights_behind"] > 0


def test_plan_and_explain_on_the_command_line(tmp_path: Path, cli: Cli) -> None:
    shown = cli("plan", str(SCENES / "spotlit.scn"), "--size", "64x64")
    assert shown.returncode == 0, shown.stderr
    assert "skipped  refraction rays: no transparent body" in shown.stdout
    assert "needed   fog: fog distance 6000" in shown.stdout
    explained = cli(
        "render",
        str(SCENES / "glass8.scn"),
        "-o",
        str(tmp_path / "g.exr"),
        "--size",
        "64x64",
        "--explain",
    )
    assert explained.returncode == 0, explained.stderr
    assert "render plan (64x64):" in explained.stdout
    assert "refraction rays: " in explained.stdout and "measured (" in explained.stdout
    assert "bounding boxes missed (their contents never looked at): " in explained.stdout


@pytest.mark.parametrize("depth", [1, 2])
def test_the_estimated_primary_rays_are_the_counted_extremes(depth: int) -> None:
    compiled = compiled_scene(SCENES / "spotlit.scn")
    settings = RenderSettings(width=100, height=70, aa_depth=depth, tile_size=32)
    low, high = plan_for(compiled, settings).primary_rays
    # No pixel refined (a threshold nothing exceeds), and every pixel refined.
    none = RenderSettings(**{**settings.__dict__, "aa_threshold": 1e9})
    every = RenderSettings(**{**settings.__dict__, "without": ("edges-only",)})
    assert render_compiled(compiled, none).counters["primary_rays"] == low
    assert render_compiled(compiled, every).counters["primary_rays"] == high
