"""The tracer's shortcuts: each exact one leaves the image bit for bit as it
is without it, while doing less of the work it claims to skip; the adaptive
ones stay within their threshold."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from portray import _core
from portray.compiler import compiled_scene
from portray.plan import plan_for
from portray.rendering import RenderSettings, render_compiled

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).parents[2] / "scenes"

# Lights on both sides of the spheres, a spot aimed away from half of
# them, a fill light, and glass for secondary rays.
EXERCISE = """camera at (0, 300, 900)
target at (0, 50, 0)
ambient intensity 0.1 white
light point intensity 3e5 white at (300, 600, 300)
light point intensity 2e5 light blue at (-400, 300, -400)
light point intensity 50 light red at (0, 900, 0)
light fill point intensity 2e4 white at (0, 200, 800)
light spot(20, 25) intensity 4e5 white at (0, 800, 0) toward (300, 0, 0)
object is dull medium gray block at (0, -10, 0) scale (800, 10, 800)
object is shiny smooth white sphere at (-150, 100, 0) scale (100, 100, 100)
object is shiny smooth light yellow sphere at (150, 100, -100) scale (100, 100, 100)
object is smoothest shiniest trans(300, 1.5) white sphere at (0, 80, 200) scale (80, 80, 80)
object is dull light gray block at (-500, 60, -500) scale (60, 60, 60)
"""

EXACT = [
    "hierarchy",
    "shadow-cache",
    "light-buffer",
    "camera-buffer",
    "convex-exit",
    "lights-behind",
    "spot-cones",
    "fill-lights",
    "shared-edges",
]


@pytest.fixture(scope="module")
def exercise() -> _core.CompiledScene:
    return _core.compile_text(EXERCISE, "exercise.scn", ".")


def render(compiled: _core.CompiledScene, *without: str, aa: bool = True):
    settings = RenderSettings(width=64, height=64, without=without)
    if not aa:
        settings = RenderSettings(width=64, height=64, without=without, aa_threshold=None)
    return render_compiled(compiled, settings)


def test_the_names_are_the_cores() -> None:
    assert sorted(_core.SHORTCUTS) == sorted(
        [*EXACT, "faint-lights", "adaptive-depth", "edges-only"]
    )


@pytest.mark.parametrize("shortcut", EXACT)
def test_an_exact_shortcut_changes_nothing(exercise: _core.CompiledScene, shortcut: str) -> None:
    taken = render(exercise)
    left = render(exercise, shortcut)
    np.testing.assert_array_equal(taken.xyz, left.xyz)


def test_a_scene_of_few_objects_is_searched_object_by_object() -> None:
    # Spotlit's four objects: no hierarchy to walk, with or without the shortcut.
    spotlit = compiled_scene(SCENES / "spotlit.scn")
    assert spotlit.object_count == _core.SCAN_MOST_OBJECTS
    taken = render(spotlit)
    assert taken.counters["boxes_tested"] == 0 < taken.counters["objects_tested"]
    assert render(spotlit, "hierarchy").counters == taken.counters
    assert "tested one by one" in plan_for(spotlit, RenderSettings()).describe()
    # Its primary rays test only the objects showing in their camera buffer cell.
    assert taken.counters["camera_buffered"] == taken.counters["primary_rays"]
    unbuffered = render(spotlit, "camera-buffer")
    np.testing.assert_array_equal(unbuffered.xyz, taken.xyz)
    assert unbuffered.counters["objects_tested"] > taken.counters["objects_tested"]
    assert "camera buffer" in plan_for(spotlit, RenderSettings()).describe()
    # One more object, and rays walk the hierarchy.
    exercise = _core.compile_text(EXERCISE, "exercise.scn", ".")
    assert exercise.object_count > _core.SCAN_MOST_OBJECTS
    assert render(exercise).counters["boxes_tested"] > 0
    assert "four-wide bounding volume hierarchy" in plan_for(exercise, RenderSettings()).describe()


# Opaque CSG only (so every cell may be listed): a light inside a shell
# with a hole, one a hair above a block's top, one far off at an angle.
SHELL = (
    "camera at (0, 300, 900)\n"
    "target at (0, 50, 0)\n"
    "ambient intensity 0.05 white\n"
    "light point intensity 3e5 white at (0, 100, 0)\n"
    "light point intensity 2e5 light yellow at (250, 200.000001, 0)\n"
    "light spot(40, 5) intensity 4e5 light blue at (-600, 500, 300) toward (0, 0, 0)\n"
    "object is dull medium gray block at (0, -10, 0) scale (800, 10, 800)\n"
    "object is (dull white sphere at (0, 100, 0) scale (150, 150, 150)"
    " - dull white sphere at (0, 100, 0) scale (140, 140, 140))"
    " - dull white cylinder at (0, 250, 0) scale (200, 60, 60) rotate (0, 0, 90)\n"
    "object is shiny light red block at (250, 100, 0) scale (50, 100, 50)\n"
    "object is shiny smooth light green sphere at (-250, 80, 100) scale (80, 80, 80)"
    " & shiny smooth light green block at (-250, 80, 100) scale (65, 65, 65)\n"
)


def test_the_light_buffer_changes_nothing_near_and_inside_objects() -> None:
    shell = _core.compile_text(SHELL, "shell.scn", ".")
    # Without the shadow cache, which answers most blocked rays first.
    taken = render(shell, "shadow-cache")
    left = render(shell, "shadow-cache", "light-buffer")
    assert taken.counters["light_buffered"] > 0.9 * taken.counters["shadow_rays"]
    assert taken.xyz[..., 1].max() > 0.05 * taken.white[1]
    np.testing.assert_array_equal(taken.xyz, left.xyz)
    np.testing.assert_array_equal(render(shell).xyz, left.xyz)


def crowd() -> str:
    """Forty objects under two beams and a point light: a floor reaching
    behind the camera (in every cell of the camera buffer), a glass sphere
    around the camera and one among the others (whose cells defer to the
    hierarchy), CSG objects, and spheres and blocks on a grid, some nearly
    touching and one a hair from a beam's column of another."""
    lines = [
        "camera at (0, 150, 700)",
        "target at (0, 50, 0)",
        "ambient intensity 0.1 white",
        "light beam intensity 0.8 white at (1, 2, 1) toward (0, 0, 0)",
        "light beam intensity 0.5 light blue at (-2, 1, 0.5) toward (0, 0, 0)",
        "light point intensity 1e5 light yellow at (0, 400, 300)",
        "object is dull medium gray block at (0, -10, 0) scale (3000, 10, 3000)",
        "object is smoothest shiniest trans(300, 1.5) white sphere at (0, 150, 700)"
        " scale (20, 20, 20)",
        "object is smoothest shiniest trans(300, 1.5) white sphere at (40, 60, 100)"
        " scale (30, 30, 30)",
        "object is (dull white sphere at (-200, 60, 0) scale (60, 60, 60)"
        " - dull white block at (-200, 100, 0) scale (40, 40, 80))",
        "object is shiny light red block at (200, 40, -50) scale (40, 40, 40)"
        " & shiny light red sphere at (200, 40, -50) scale (50, 50, 50)",
    ]
    for row in range(5):
        for column in range(7):
            x, z = column * 70 - 210, row * 70 - 300
            shape = "sphere" if (row + column) % 2 else "block"
            lines.append(
                f"object is shiny smooth light moderate blue {shape} at ({x}, 25, {z}) "
                f"scale (25.000001, 25, 25)"
            )
    return "\n".join(lines) + "\n"


def test_the_camera_and_beam_buffers_change_nothing() -> None:
    compiled = _core.compile_text(crowd(), "crowd.scn", ".")
    assert compiled.object_count > _core.SCAN_MOST_OBJECTS
    taken = render(compiled, "shadow-cache")
    # Some primary rays answered from the camera buffer, some (those whose
    # cells list too many objects) from the hierarchy; shadow rays toward
    # the beams from the beam buffer, but not in the columns of the glass.
    assert 0.5 * taken.counters["primary_rays"] < taken.counters["camera_buffered"]
    assert 0.3 * taken.counters["shadow_rays"] < taken.counters["light_buffered"]
    assert taken.counters["light_buffered"] < taken.counters["shadow_rays"]
    for without in (["camera-buffer"], ["light-buffer"], ["camera-buffer", "light-buffer"]):
        left = render(compiled, "shadow-cache", *without)
        np.testing.assert_array_equal(taken.xyz, left.xyz, err_msg=str(without))
    assert render(compiled, "camera-buffer").counters["camera_buffered"] == 0
    described = plan_for(compiled, RenderSettings()).describe()
    assert "camera buffer" in described and "a beam buffer across each of 2 beam(s)" in described


def test_beams_beyond_the_buffered_ones_walk_the_hierarchy() -> None:
    most = _core.BEAM_BUFFER_MOST_BEAMS
    beams = "".join(
        f"light beam intensity 0.1 white at ({k - 5}, 3, 1) toward (0, 0, 0)\n"
        for k in range(most + 2)
    )
    compiled = _core.compile_text(crowd() + beams, "beams.scn", ".")
    settings = RenderSettings(width=32, height=24, aa_threshold=None, without=("shadow-cache",))
    taken = render_compiled(compiled, settings)
    left = render_compiled(compiled, replace(settings, without=("shadow-cache", "light-buffer")))
    np.testing.assert_array_equal(taken.xyz, left.xyz)
    assert 0 < taken.counters["light_buffered"] < taken.counters["shadow_rays"]
    described = plan_for(compiled, settings).describe()
    assert f"of them {most} beams" in described
    assert f"a beam buffer across each of {most} beam(s)" in described


def test_a_region_takes_the_camera_buffer_of_its_own_pixels() -> None:
    compiled = _core.compile_text(crowd(), "crowd.scn", ".")
    settings = RenderSettings(width=64, height=48)
    whole = render_compiled(compiled, settings).xyz
    part = render_compiled(compiled, replace(settings, region=(13, 7, 30, 25)))
    np.testing.assert_array_equal(part.xyz, whole[7:32, 13:43])


def test_lights_beyond_the_buffered_ones_walk_the_hierarchy() -> None:
    most = _core.LIGHT_BUFFER_MOST_LIGHTS
    lights = "".join(
        f"light point intensity 2e3 white at ({(k % 20) * 40 - 400}, 500, {(k // 20) * 40 - 300})\n"
        for k in range(most + 20)
    )
    many = _core.compile_text(EXERCISE + lights, "many.scn", ".")
    settings = RenderSettings(width=24, height=24, aa_threshold=None)
    taken = render_compiled(many, settings)
    left = render_compiled(many, replace(settings, without=("light-buffer",)))
    np.testing.assert_array_equal(taken.xyz, left.xyz)
    assert 0 < taken.counters["light_buffered"] < taken.counters["shadow_rays"]
    assert f"at most {most}" in plan_for(many, settings).describe()


def test_each_shortcut_does_less_work(exercise: _core.CompiledScene) -> None:
    taken = render(exercise).counters
    more_shadow_rays = ["lights-behind", "spot-cones", "fill-lights", "faint-lights"]
    for shortcut in more_shadow_rays:
        assert render(exercise, shortcut).counters["shadow_rays"] > taken["shadow_rays"], shortcut
    assert render(exercise, "hierarchy").counters["objects_tested"] > taken["objects_tested"]
    # The transparent sphere sends some cells of each light to the hierarchy.
    assert 0 < taken["light_buffered"] < taken["shadow_rays"]
    unbuffered = render(exercise, "light-buffer").counters
    assert unbuffered["light_buffered"] == 0
    assert unbuffered["boxes_tested"] > taken["boxes_tested"]
    assert render(exercise, "shared-edges").counters["primary_rays"] > taken["primary_rays"]
    everywhere = render(exercise, "edges-only").counters
    assert everywhere["refined_pixels"] == 64 * 64 > taken["refined_pixels"]
    assert taken["convex_skipped"] > 0
    assert render(exercise, "convex-exit").counters["convex_skipped"] == 0
    glass = compiled_scene(SCENES / "glass8.scn")
    culled = render(glass).counters
    assert culled["depth_culled"] > 0
    full = render(glass, "adaptive-depth").counters
    assert full["reflection_rays"] + full["refraction_rays"] > (
        culled["reflection_rays"] + culled["refraction_rays"]
    )


@pytest.mark.parametrize("shortcut", ["faint-lights", "adaptive-depth"])
def test_an_adaptive_shortcut_stays_near_its_threshold(
    exercise: _core.CompiledScene, shortcut: str
) -> None:
    # One ray per pixel: with supersampling, a change under the threshold
    # can still tip a pixel's decision to refine, which changes it by more.
    taken = render(exercise, aa=False)
    left = render(exercise, shortcut, aa=False)
    # What each shading point leaves out is under 1/512 of white in every
    # band, summed over its lights, and a ray tree has a few such points
    # (their weights summing to little more than 1). A secondary ray left
    # out has a weight under 1/512, but brings what it sees: at most the
    # brightest radiance in the picture (here highlights of Y = 39).
    change = np.abs(taken.xyz - left.xyz).max() / taken.white[1]
    brightest = 1.0 if shortcut == "faint-lights" else float(left.xyz.max() / left.white[1])
    assert 0 < change < 4 / 512 * brightest


def test_an_unknown_shortcut_is_refused() -> None:
    with pytest.raises(
        ValueError, match="no shortcut is called 'bvh'; the shortcuts are hierarchy"
    ):
        RenderSettings(without=("bvh",))


def test_the_command_line_takes_and_checks_shortcuts(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "exercise.scn"
    scene.write_text(EXERCISE)
    command = ["render", str(scene), "--size", "32x32"]
    ok = cli(
        *command, "-o", str(tmp_path / "a.exr"), "--without", "hierarchy", "--without", "spot-cones"
    )
    assert ok.returncode == 0, ok.stderr
    bad = cli(*command, "-o", str(tmp_path / "b.exr"), "--without", "bvh")
    assert bad.returncode == 2
    assert "invalid choice: 'bvh'" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "b.exr").exists()
