"""The distributed effects (issue 22): the same image for any thread count,
tile size, band or cluster split; sized lights that light as point lights
of the same intensity from afar; a lens sharp on its plane of focus;
adaptive sampling; scenes without the effects rendered as before; and the
plan's account of them."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from portray import _core
from portray.cli import build_parser
from portray.compiler import compiled_scene
from portray.distributed import Cluster
from portray.errors import SettingsError
from portray.plan import plan_for
from portray.rendering import BandedRender, RenderSettings, render_compiled
from portray.settings import DEFAULT_SPP

SCENES = Path(__file__).resolve().parents[2] / "scenes"

EVERY_EFFECT = """
camera at (0, 150, 900)
target at (0, 60, 0)
aperture 1.4
focus at (0, 60, 100)
ambient intensity 0.05 white
background dark grayish blue
light sphere(60) intensity 6e5 white at (300, 700, 300)
light rectangle(200, 100) intensity 2e5 light orange at (-400, 300, 200) toward (0, 0, 0)
object is glossy shiny rough white sphere at (-120, 60, 0) scale (60, 60, 60)
object is glossy smoother shiniest trans(500, 1.5) white sphere at (120, 60, 100) scale (60, 60, 60)
object is dull smooth red block at (0, 40, -200) scale (300, 40, 20)
object is glossy roughest dull white block at (0, -10, 0) scale (800, 10, 800)
"""


RAYS = (
    "primary_rays",
    "reflection_rays",
    "refraction_rays",
    "shadow_rays",
    "light_samples",
    "lobe_samples",
    "distributed_pixels",
)


def compiled_text(text: str) -> _core.CompiledScene:
    return _core.compile_text(text, "<string>", ".")


def lit_floor(light: str, *, blocker: bool = True) -> str:
    """A diffuse floor under ``light``, with a sphere over it that casts a
    shadow (or not)."""
    return (
        "camera at (0, 400, 900)\ntarget at (0, 0, 0)\nambient intensity 0 white\n"
        f"{light}\n"
        "object is dullest roughest white block at (0, -10, 0) scale (1000, 10, 1000)\n"
        + (
            "object is dullest roughest gray sphere at (0, 80, 0) scale (60, 60, 60)\n"
            if blocker
            else ""
        )
    )


def luminance(settings: RenderSettings, text: str) -> np.ndarray:
    return render_compiled(compiled_text(text), settings).xyz[..., 1].astype(float)


def test_same_image_for_any_thread_count_tile_size_and_band() -> None:
    compiled = compiled_text(EVERY_EFFECT)
    base = RenderSettings(width=48, height=36, spp=8, threads=1, tile_size=16)
    reference = render_compiled(compiled, base)
    assert reference.counters["distributed_pixels"] == 48 * 36
    assert reference.counters["light_samples"] > 0 and reference.counters["lobe_samples"] > 0
    for threads, tile in [(2, 16), (2, 5), (3, 1), (1, 64)]:
        other = render_compiled(compiled, replace(base, threads=threads, tile_size=tile))
        assert np.array_equal(reference.xyz, other.xyz), (threads, tile)
        # The same rays (the shadow cache's savings depend on the order).
        for name in RAYS:
            assert other.counters[name] == reference.counters[name], name
    bands = np.concatenate(list(BandedRender(compiled, base, rows=7)))
    assert np.array_equal(bands, reference.xyz)
    corner = render_compiled(compiled, replace(base, region=(13, 5, 20, 17)))
    assert np.array_equal(corner.xyz, reference.xyz[5:22, 13:33])


def test_same_image_on_a_cluster() -> None:
    compiled = compiled_text(EVERY_EFFECT)
    settings = RenderSettings(width=64, height=48, spp=4)
    local = render_compiled(compiled, settings)
    with Cluster("local:2") as cluster:
        [split] = cluster.render([(compiled, settings)], unit=24)
    assert np.array_equal(split.xyz, local.xyz)
    # No pixel is traced twice: the distributed sampler shares no corners.
    assert split.counters["primary_rays"] == local.counters["primary_rays"] == 64 * 48 * 4


def test_a_scene_without_the_effects_is_rendered_as_before() -> None:
    compiled = compiled_scene(SCENES / "glass8.scn")
    settings = RenderSettings(width=40, height=30)
    before = render_compiled(compiled, settings)
    assert before.counters["distributed_pixels"] == 0
    for spp, error in [(1, None), (4096, 0.5)]:
        other = render_compiled(compiled, replace(settings, spp=spp, spp_error=error))
        assert np.array_equal(before.xyz, other.xyz)
        assert other.counters == before.counters
    # `glossy smoothest` is `smoothest`: the mirror path, the same picture.
    mirror = "camera at (0, 0, 10)\nlight point intensity 80 white at (5, 5, 5)\n"
    plain = luminance(settings, mirror + "object is smoothest shiny white sphere at (0, 0, 0)")
    glossy = luminance(
        settings, mirror + "object is glossy smoothest shiny white sphere at (0, 0, 0)"
    )
    assert np.array_equal(plain, glossy)


@pytest.mark.parametrize("blocker", [False, True], ids=["unshadowed", "shadowed"])
def test_a_small_sphere_light_is_a_point_light(blocker: bool) -> None:
    settings = RenderSettings(width=48, height=36, spp=16)
    point = luminance(
        replace(settings, aa_threshold=None),
        lit_floor("light point intensity 4e5 white at (200, 600, 100)", blocker=blocker),
    )
    sphere = luminance(
        settings,
        lit_floor("light sphere(2) intensity 4e5 white at (200, 600, 100)", blocker=blocker),
    )
    # The point light's picture through pixel centres, the sphere's over
    # the pixels' area: they differ only at the edges of objects and shadows.
    relative = np.abs(sphere - point) / point.mean()
    assert np.median(relative) < 1e-3
    assert relative.mean() < 0.03
    if not blocker:
        # A uniform sphere lights an unshadowed floor exactly as a point.
        floor = relative[18:, :]
        assert floor.max() < 0.02


def test_far_away_sized_lights_are_point_lights() -> None:
    settings = RenderSettings(width=40, height=30, spp=16)
    far = (20000, 60000, 10000)
    at = f"at ({far[0]}, {far[1]}, {far[2]})"
    point = luminance(
        replace(settings, aa_threshold=None), lit_floor(f"light point intensity 4e9 white {at}")
    )
    sphere = luminance(settings, lit_floor(f"light sphere(200) intensity 4e9 white {at}"))
    rectangle = luminance(
        settings,
        lit_floor(f"light rectangle(300, 200) intensity 4e9 white {at} toward (0, 0, 0)"),
    )
    for sized in (sphere, rectangle):
        relative = np.abs(sized - point) / point.mean()
        assert np.median(relative) < 2e-3 and relative.mean() < 0.03


def test_a_sized_light_softens_its_shadow() -> None:
    settings = RenderSettings(width=64, height=48, spp=64)

    def shadow(radius: float) -> np.ndarray:
        light = f"light sphere({radius}) intensity 4e5 white at (500, 500, 0)"
        lit = luminance(settings, lit_floor(light, blocker=False))
        # The share of the light reaching each point of the floor (and the
        # blocker's own pixels, the same in both).
        share: np.ndarray = luminance(settings, lit_floor(light))[12:] / lit[12:]
        return share

    hard, soft = shadow(1), shadow(150)
    # A smaller umbra, a penumbra spread over many more pixels.
    assert (soft < 0.05).sum() < 0.8 * (hard < 0.05).sum()

    def partly_lit(share: np.ndarray) -> int:
        return int(((share > 0.05) & (share < 0.95)).sum())

    assert partly_lit(soft) > 1.5 * partly_lit(hard)


def test_split_light_samples_are_the_same_for_any_thread_count_and_region() -> None:
    compiled = compiled_text(EVERY_EFFECT)
    base = RenderSettings(width=40, height=30, spp=4, threads=1, tile_size=16, light_samples=4)
    reference = render_compiled(compiled, base)
    for threads, tile in [(2, 16), (2, 5), (3, 1)]:
        other = render_compiled(compiled, replace(base, threads=threads, tile_size=tile))
        assert np.array_equal(reference.xyz, other.xyz), (threads, tile)
        for name in RAYS:
            assert other.counters[name] == reference.counters[name], name
    corner = render_compiled(compiled, replace(base, region=(13, 5, 20, 17)))
    assert np.array_equal(corner.xyz, reference.xyz[5:22, 13:33])
    bands = np.concatenate(list(BandedRender(compiled, base, rows=7)))
    assert np.array_equal(bands, reference.xyz)
    # Four points on each sized light at every hit, and the same ray paths.
    one = render_compiled(compiled, replace(base, light_samples=1))
    assert reference.counters["light_samples"] == 4 * one.counters["light_samples"]
    for name in ("primary_rays", "reflection_rays", "refraction_rays", "lobe_samples"):
        assert reference.counters[name] == one.counters[name], name
    # One a hit is the default.
    default = render_compiled(compiled, RenderSettings(width=40, height=30, spp=4))
    assert np.array_equal(default.xyz, one.xyz)


def test_split_light_samples_smooth_the_penumbra_alone() -> None:
    settings = RenderSettings(width=48, height=36, aa_threshold=None)
    text = lit_floor(
        "light rectangle(300, 200) intensity 4e5 white at (500, 500, 0) toward (0, 0, 0)"
    )
    converged = luminance(replace(settings, spp=256, light_samples=4), text)
    few = luminance(replace(settings, spp=4), text)
    split = luminance(replace(settings, spp=4, light_samples=64), text)
    more_rays = luminance(replace(settings, spp=64), text)
    floor = slice(12, None)

    def error(image: np.ndarray) -> float:
        """The 90th percentile of the floor's error, relative to the mean:
        the shadow's noise, above the few pixels on the edges of objects
        (there 4 points of the pixel's area are 4 whatever the split)."""
        relative = np.abs(image[floor] - converged[floor]) / converged.mean()
        return float(np.percentile(relative, 90))

    # The same picture, and at 4 rays a pixel with 64 points on the light
    # as smooth as 64 rays a pixel.
    assert abs(split[floor].mean() / converged[floor].mean() - 1) < 3e-3
    assert error(split) < 0.25 * error(few)
    assert error(split) < 1.5 * error(more_rays)


def test_light_samples_are_checked() -> None:
    with pytest.raises(
        SettingsError, match="the light samples per sized light must be 1 to 256, not 0"
    ):
        RenderSettings(light_samples=0)
    with pytest.raises(TypeError, match=r"RenderSettings\.light_samples must be a whole number"):
        RenderSettings(light_samples=2.0)  # type: ignore[arg-type]


def test_the_lens_is_sharp_on_its_plane_of_focus() -> None:
    # White bars against black, on the plane of focus and far in front of it.
    def bars(depth: float, f_number: float) -> np.ndarray:
        text = (
            "camera at (0, 0, 1000)\ntarget at (0, 0, 0)\nfocal length 50\n"
            f"aperture {f_number}\nfocus at (0, 0, 0)\nambient intensity 1 white\n"
            "background black\n"
        ) + "".join(
            f"object is dullest white block at ({x}, 0, {depth}) scale (8, 200, 1)\n"
            for x in range(-200, 201, 40)
        )
        return luminance(RenderSettings(width=64, height=32, spp=64), text)

    def contrast(image: np.ndarray) -> float:
        return float(np.abs(np.diff(image[16], axis=0)).sum())

    # On the plane, a wide lens makes the pinhole's picture (f/1e6 is one).
    sharp, pinhole = bars(0, 1.0), bars(0, 1e6)
    assert np.abs(sharp - pinhole).max() < 0.1
    assert abs(contrast(sharp) / contrast(pinhole) - 1) < 0.05
    # Off it, blurred: f/0.5 spreads each point of the bars over 50 units.
    assert contrast(bars(500, 0.5)) < 0.5 * contrast(bars(500, 1e6))


def test_adaptive_sampling_stops_where_the_pixel_is_known() -> None:
    compiled = compiled_text(EVERY_EFFECT)
    full = render_compiled(compiled, RenderSettings(width=40, height=30, spp=256))
    adaptive = render_compiled(
        compiled, RenderSettings(width=40, height=30, spp=256, spp_error=0.01)
    )
    pixels = 40 * 30
    assert 0 < adaptive.counters["stopped_early"] <= pixels
    assert 16 * pixels <= adaptive.counters["primary_rays"] < full.counters["primary_rays"]
    # Each pixel within a few of its standard errors: 1% of its luminance.
    y, y_full = adaptive.xyz[..., 1], full.xyz[..., 1]
    relative = np.abs(y - y_full) / np.maximum(y_full, 1e-3)
    assert np.median(relative) < 0.01 and np.mean(relative < 0.05) > 0.97
    again = render_compiled(
        compiled, RenderSettings(width=40, height=30, spp=256, spp_error=0.01, threads=1)
    )
    assert np.array_equal(again.xyz, adaptive.xyz)


def test_adaptive_sampling_by_colour_stops_where_the_colour_is_known() -> None:
    compiled = compiled_text(EVERY_EFFECT)
    settings = RenderSettings(width=40, height=30, spp=256)
    full = render_compiled(compiled, settings)
    adaptive = render_compiled(compiled, replace(settings, spp_lab_error=0.5))
    pixels = 40 * 30
    assert 0 < adaptive.counters["stopped_early"] <= pixels
    assert 16 * pixels <= adaptive.counters["primary_rays"] < full.counters["primary_rays"]
    # The luminance rule at the same rays asks more of the dark pixels: the
    # colour rule's rays go to the bright ones' edges and penumbrae.
    y, y_full = adaptive.xyz[..., 1], full.xyz[..., 1]
    relative = np.abs(y - y_full) / np.maximum(y_full, 1e-3)
    assert np.median(relative) < 0.02
    # Both rules together: each must hold, so no fewer rays than either.
    both = render_compiled(compiled, replace(settings, spp_lab_error=0.5, spp_error=0.01))
    by_luminance = render_compiled(compiled, replace(settings, spp_error=0.01))
    assert both.counters["primary_rays"] >= max(
        adaptive.counters["primary_rays"], by_luminance.counters["primary_rays"]
    )
    # The same picture for any threads and tiles.
    again = render_compiled(compiled, replace(settings, spp_lab_error=0.5, threads=1, tile_size=7))
    assert np.array_equal(again.xyz, adaptive.xyz)
    with pytest.raises(SettingsError, match="the adaptive colour error must be a finite number"):
        RenderSettings(spp_lab_error=0.0)
    text = plan_for(compiled, replace(settings, spp_lab_error=0.5)).describe()
    assert "adaptive by colour: a pixel stops once the standard error of its CIELAB" in text


def test_light_samples_on_the_command_line_and_in_the_plan(tmp_path: Path) -> None:
    scene = tmp_path / "every.scn"
    scene.write_text(EVERY_EFFECT)
    options = build_parser().parse_args(
        ["render", str(scene), "-o", "x.exr", "--light-samples", "4", "--spp-lab-error", "1"]
    )
    assert (options.light_samples, options.spp_lab_error) == (4, 1.0)
    settings = RenderSettings(width=40, height=30, spp=32, light_samples=4)
    text = plan_for(compiled_text(EVERY_EFFECT), settings).describe()
    assert "light-sample splitting (--light-samples 4): 4 points and shadow rays" in text
    assert ", 4 for a sized one (--light-samples)" in text
    plain = plan_for(compiled_text(EVERY_EFFECT), replace(settings, light_samples=1)).describe()
    assert "light-sample splitting" not in plain


def test_the_plan_names_each_effect_and_why() -> None:
    plan = plan_for(compiled_text(EVERY_EFFECT), RenderSettings(width=40, height=30, spp=32))
    text = plan.describe()
    for line in [
        "needed   depth of field: aperture f/1.4",
        "needed   soft shadows: 1 sphere and 1 rectangle light(s)",
        "needed   glossy rays: 3 glossy material(s) (m = 0.1, 0.3, 0.5)",
        "needed   distributed sampling: 32 rays per pixel (--spp)",
        "skipped  anti-aliasing: not used: the distributed sampler",
        "estimated primary rays: 38,400 (32 through every pixel)",
    ]:
        assert line in text, text
    plain = plan_for(compiled_scene(SCENES / "spotlit.scn"), RenderSettings()).describe()
    assert "skipped  distributed sampling: off: no aperture, sized light or glossy surface" in plain
    assert "the report's adaptive supersampler" in plain


def test_render_and_plan_take_spp_and_spp_error(tmp_path: Path) -> None:
    scene = tmp_path / "every.scn"
    scene.write_text(EVERY_EFFECT)
    options = build_parser().parse_args(["plan", str(scene), "--spp", "8", "--spp-error", "0.1"])
    assert (options.spp, options.spp_error) == (8, 0.1)
    # The default the help names is RenderSettings's.
    helped = subprocess.run(
        [sys.executable, "-I", "-m", "portray", "render", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert f"rays per pixel (default {DEFAULT_SPP})" in " ".join(helped.stdout.split())
    shown = subprocess.run(
        [
            sys.executable,
            "-I",
            "-m",
            "portray",
            "render",
            str(scene),
            "-o",
            str(tmp_path / "e.exr"),
            "--size",
            "16x12",
            "--spp",
            "16",
            "--spp-error",
            "0.05",
            "--explain",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert shown.returncode == 0, shown.stderr
    assert (
        "adaptive: a pixel stops once its luminance's standard error is below 0.05" in shown.stdout
    )
    assert "pixels estimated by the distributed sampler: 192" in shown.stdout
    refused = subprocess.run(
        [
            sys.executable,
            "-I",
            "-m",
            "portray",
            "render",
            str(scene),
            "-o",
            str(tmp_path / "e.exr"),
            "--spp",
            "2000000",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert refused.returncode != 0
    assert "the samples per pixel must be 1 to 1048576, not 2000000" in refused.stderr
