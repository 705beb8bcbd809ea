"""Motion blur (issue 23 item 2): a ball moving at constant speed blurs into
a streak whose coverage along its path is the analytic fraction of the
shutter interval; a shutter angle of 0, a static scene and a scene whose
motion has stopped give the sharp frame bit for bit; a blurred frame is the
same for any thread count, tile, band or region, and finite; the settings
and the plan say what is done."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from portray import _core
from portray.distributed import units_of
from portray.errors import SceneError, SettingsError
from portray.motion import FrameBands, frame_slices, render_frame, render_slices
from portray.plan import plan_for
from portray.rendering import BandedRender, RenderSettings, render_compiled
from portray.scene.loader import Sequence, compile_frame

SCENES = Path(__file__).resolve().parents[2] / "scenes"

# A flat white ball lit by ambient light alone on black, its centre moving
# from x = -240 to 240 while frame 1's shutter is open (24 fps, 180°).
STREAK = """sequence frames 2 rate 24 shutter 180
camera at (0, 0, 2000)
target at (0, 0, 0)
ambient intensity 1 white
background black
object is white sphere at (expr(-240 + 23040 * t), 0, 0) scale (60, 60, 60)
"""

MOVING = """sequence frames 6 rate 24
camera at (0, 100, 1500)
target at (0, 0, 0)
ambient intensity 0.2 white
light point intensity 3e6 white at (500, 900, 900)
object is shiny smooth vivid red sphere at (expr(-400 + 9600 * t), 60, 0) scale (90, 90, 90)
object is gray sphere at (0, -40, -300) scale (120, 120, 120)
"""


def scene(tmp_path: Path, text: str, name: str = "scene.scn") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def sharp_frame(path: Path, frame: int, settings: RenderSettings) -> np.ndarray:
    return render_compiled(compile_frame(path, frame).scene, settings).xyz


def coverage(column: float, start: float, end: float, radius: float) -> float:
    """The fraction of the shutter interval during which a disk of
    ``radius`` moving at constant speed from ``start`` to ``end`` covers
    the point ``column`` on the line it moves along."""
    low, high = sorted(
        ((column - radius - start) / (end - start), (column + radius - start) / (end - start))
    )
    return max(0.0, min(1.0, high) - max(0.0, low))


def disk(luminance: np.ndarray) -> tuple[float, float]:
    """The centre column and the half width of the lit run of a row."""
    lit = np.flatnonzero(luminance > 0.5 * luminance.max())
    return (lit[0] + lit[-1] + 1) / 2, (lit[-1] + 1 - lit[0]) / 2


def test_a_moving_ball_streaks_by_the_fraction_of_the_shutter_it_covers(tmp_path: Path) -> None:
    path = scene(tmp_path, STREAK)
    settings = RenderSettings(width=160, height=40, spp=64, aa_threshold=None)
    blurred = render_frame(path, 1, settings=settings).xyz[..., 1].astype(float)
    # The disk where the shutter opens and where it closes: the sharp
    # frames at t = 0 and t = 1/48 s (frame 2 at 48 a second).
    shut = Sequence(2, 48.0, shutter=0.0)
    opening = render_frame(path, 1, sequence=shut, settings=settings).xyz[..., 1]
    closing = render_frame(path, 2, sequence=shut, settings=settings).xyz[..., 1]
    row = 20
    value = float(opening[row].max())
    start, radius = disk(opening[row])
    end, radius_at_end = disk(closing[row])
    assert abs(radius - radius_at_end) <= 1
    expected = np.array([coverage(c + 0.5, start, end, radius) for c in range(160)])
    measured = blurred[row] / value
    # 64 time samples a pixel over 64 slices: steps of 1/64, and the pixel's
    # own width at the ends of the streak.
    assert np.abs(measured - expected).max() < 0.05
    assert abs(measured.mean() - expected.mean()) < 0.005
    # The middle of the streak is covered for 2 r / d of the shutter.
    middle = int((start + end) / 2)
    assert measured[middle - 3 : middle + 3] == pytest.approx(2 * radius / (end - start), abs=0.03)
    # The ball's light is spread, not lost: the same as the sharp frames'.
    total = blurred.sum()
    assert total == pytest.approx((opening.sum() + closing.sum()) / 2, rel=0.03)


def test_a_shutter_of_0_gives_the_sharp_frame_bit_for_bit(tmp_path: Path) -> None:
    path = scene(tmp_path, MOVING)
    settings = RenderSettings(width=48, height=32, spp=16)
    shut = Sequence(6, 24.0, shutter=0.0)
    slices = frame_slices(path, 3, sequence=shut, settings=settings)
    assert (slices.still, slices.times) == ("closed shutter", (2 / 24,))
    sharp = render_compiled(compile_frame(path, 3, sequence=shut).scene, settings)
    result = render_frame(path, 3, sequence=shut, settings=settings)
    assert np.array_equal(result.xyz.view(np.uint32), sharp.xyz.view(np.uint32))
    assert result.counters == sharp.counters
    assert result.counters["distributed_pixels"] == 0
    # The blurred frame is another picture.
    blurred = render_frame(path, 3, settings=settings)
    assert blurred.counters["distributed_pixels"] == 48 * 32
    assert not np.array_equal(blurred.xyz, sharp.xyz)


def test_a_scene_whose_motion_has_stopped_renders_its_sharp_frame(tmp_path: Path) -> None:
    path = scene(
        tmp_path,
        "sequence frames 6 rate 24\ncamera at (0, 0, 1500)\n"
        "light point intensity 3e6 white at (500, 900, 900)\n"
        "object is white sphere at spline(0: (-400, 0, 0), 0.1: (0, 0, 0)) scale (90, 90, 90)\n",
    )
    settings = RenderSettings(width=40, height=30, spp=16)
    assert frame_slices(path, 1, settings=settings).blurred
    slices = frame_slices(path, 4, settings=settings)
    assert slices.still == "still" and not slices.blurred
    result = render_frame(path, 4, settings=settings)
    sharp = render_compiled(compile_frame(path, 4).scene, settings)
    assert np.array_equal(result.xyz.view(np.uint32), sharp.xyz.view(np.uint32))
    assert result.counters == sharp.counters


def test_a_static_scene_renders_as_before() -> None:
    settings = RenderSettings(width=40, height=30)
    slices = frame_slices(SCENES / "spotlit.scn", 1, settings=settings)
    assert slices.still == "static" and not slices.animated
    result = render_frame(SCENES / "spotlit.scn", 1, settings=settings)
    sharp = render_compiled(compile_frame(SCENES / "spotlit.scn", 1).scene, settings)
    assert np.array_equal(result.xyz.view(np.uint32), sharp.xyz.view(np.uint32))
    assert result.counters == sharp.counters


def test_a_blurred_frame_is_the_same_for_any_thread_count_tile_band_and_region(
    tmp_path: Path,
) -> None:
    path = scene(tmp_path, MOVING)
    base = RenderSettings(width=48, height=36, spp=8, threads=1, tile_size=16)
    slices = frame_slices(path, 2, settings=base)
    assert slices.blurred and len(slices.scenes) == 8
    reference = render_slices(slices, base)
    assert np.isfinite(reference.xyz).all()
    assert reference.counters["non_finite_samples"] == 0
    assert reference.counters["primary_rays"] == 48 * 36 * 8
    for threads, tile in [(2, 16), (2, 5), (3, 1), (1, 64)]:
        other = render_slices(slices, replace(base, threads=threads, tile_size=tile))
        assert np.array_equal(reference.xyz, other.xyz), (threads, tile)
    bands = np.concatenate(list(FrameBands(slices, base, rows=7)))
    assert np.array_equal(bands, reference.xyz)
    corner = render_slices(slices, replace(base, region=(13, 5, 20, 17)))
    assert np.array_equal(corner.xyz, reference.xyz[5:22, 13:33])
    # Compiled again, the same picture.
    again = render_frame(path, 2, settings=base)
    assert np.array_equal(again.xyz, reference.xyz)


def test_a_blurred_frame_split_as_a_cluster_splits_it_is_the_same(tmp_path: Path) -> None:
    # What a cluster's worker does with a unit (portray.distributed): the
    # scenes rebuilt from their .csd text, one region rendered; the units
    # put together are the frame.
    path = scene(tmp_path, MOVING)
    settings = RenderSettings(width=40, height=30, spp=4)
    slices = frame_slices(path, 2, settings=settings)
    whole = render_slices(slices, settings)
    shipped = replace(
        slices,
        scenes=tuple(
            _core.read_csd_text(each.to_csd(), f"slice{index}.csd", ".")
            for index, each in enumerate(slices.scenes)
        ),
    )
    split = np.zeros_like(whole.xyz)
    rays = 0
    for x, y, width, height in units_of(40, 30, 12):
        unit = render_slices(shipped, replace(settings, region=(x, y, width, height)))
        split[y : y + height, x : x + width] = unit.xyz
        rays += unit.counters["primary_rays"]
    assert np.array_equal(split, whole.xyz)
    assert rays == whole.counters["primary_rays"] == 40 * 30 * 4


def test_sharp_frame_bands_are_the_sharp_render(tmp_path: Path) -> None:
    path = scene(tmp_path, MOVING)
    settings = RenderSettings(width=32, height=20)
    slices = frame_slices(path, 2, settings=replace(settings, time_samples=1))
    assert slices.still == "one time sample"
    bands = np.concatenate(list(FrameBands(slices, settings, rows=6)))
    whole = np.concatenate(list(BandedRender(compile_frame(path, 2).scene, settings, rows=6)))
    assert np.array_equal(bands, whole)


def test_adaptive_sampling_takes_the_blur_too(tmp_path: Path) -> None:
    path = scene(tmp_path, MOVING)
    settings = RenderSettings(width=40, height=30, spp=128, spp_error=0.05)
    slices = frame_slices(path, 2, settings=settings)
    assert len(slices.scenes) == 64
    result = render_slices(slices, settings)
    assert 0 < result.counters["stopped_early"] < 40 * 30
    single = render_slices(slices, replace(settings, threads=1, tile_size=7))
    assert np.array_equal(result.xyz, single.xyz)
    assert np.isfinite(result.xyz).all()


def test_time_samples_set_the_slices_and_are_checked(tmp_path: Path) -> None:
    path = scene(tmp_path, MOVING)
    assert RenderSettings().time_slices == 64
    assert RenderSettings(spp=4).time_slices == 4
    assert RenderSettings(spp=4096).time_slices == 64
    for count in (1, 3, 100):
        settings = RenderSettings(spp=8, time_samples=count)
        assert len(frame_slices(path, 2, settings=settings).scenes) == count
    for count in (0, 1025):
        with pytest.raises(SettingsError, match=f"the time samples must be 1 to 1024, not {count}"):
            RenderSettings(time_samples=count)
    with pytest.raises(TypeError, match="time_samples must be a whole number or None"):
        RenderSettings(time_samples=2.5)  # type: ignore[arg-type]


def test_an_error_inside_the_shutter_names_its_time(tmp_path: Path) -> None:
    path = scene(tmp_path, "sequence frames 2 rate 24\nfog expr(0.01 - t)\n")
    compile_frame(path, 1)
    with pytest.raises(SceneError, match=r"\(at frame 1, t = 0\.0130208\d* s, while its shutter"):
        frame_slices(path, 1, settings=RenderSettings(time_samples=4))


def test_the_plan_says_whether_the_frame_is_blurred(tmp_path: Path) -> None:
    path = scene(tmp_path, MOVING)
    settings = RenderSettings(width=40, height=30, spp=16)
    blurred = frame_slices(path, 2, settings=settings)
    plan = plan_for(blurred.scenes[0], settings, motion=blurred.motion).describe()
    assert (
        "  needed   motion blur: 16 time slices of the 180° shutter (20.8333 ms from "
        "t = 0.0416667 s): each ray of a pixel is traced at its own time, in the slice it "
        "falls in (--time-samples)" in plan
    )
    assert "  needed   distributed sampling: 16 rays per pixel (--spp)" in plan
    shut = frame_slices(path, 2, sequence=Sequence(6, 24.0, 0.0), settings=settings)
    plan = plan_for(shut.scenes[0], settings, motion=shut.motion).describe()
    assert (
        "  skipped  motion blur: off: a shutter angle of 0, so a sharp frame at t = 0.0416667 s"
        in plan
    )
    assert "  skipped  distributed sampling: off" in plan
    # Without a frame the plan reads as before: no motion-blur line.
    assert "motion blur" not in plan_for(blurred.scenes[0], settings).describe()


def test_the_demo_scene_blurs_its_fast_ball_only() -> None:
    settings = RenderSettings(width=64, height=48, spp=16)
    slices = frame_slices(SCENES / "motion-blur.scn", 7, settings=settings)
    assert slices.blurred and slices.sequence == Sequence(12, 24.0, 180.0)
    blurred = render_slices(slices, settings).xyz
    assert np.isfinite(blurred).all()


def test_every_slice_takes_its_own_light_and_camera(tmp_path: Path) -> None:
    # The ambient light rises from 0 to 1 while the shutter is open: inside
    # the ball every ray sees one slice's light, and the 64 rays of a pixel
    # fall one in each of the 64 slices, so the pixel has the mean, 1/2.
    text = (
        "sequence frames 2 rate 24\ncamera at (0, 0, 1000)\nbackground black\n"
        "object is white sphere at (0, 0, 0) scale (300, 300, 300)\n"
    )
    rising = scene(tmp_path, text + "ambient intensity expr(48 * t) white\n", "rising.scn")
    steady = scene(tmp_path, text + "ambient intensity 0.5 white\n", "steady.scn")
    settings = RenderSettings(width=32, height=32, spp=64)
    blurred = render_frame(rising, 1, settings=settings).xyz
    half = render_compiled(compile_frame(steady, 1).scene, settings).xyz
    inside = (slice(12, 20), slice(12, 20))
    assert blurred[inside] == pytest.approx(half[inside], rel=1e-5)
    # A camera that pans blurs what stands still.
    panning = scene(
        tmp_path,
        "sequence frames 2 rate 24\ncamera at (expr(-200 + 19200 * t), 0, 1000)\n"
        "target at (expr(-200 + 19200 * t), 0, 0)\nambient intensity 1 white\n"
        "background black\nobject is white sphere at (0, 0, 0) scale (60, 60, 60)\n",
        "panning.scn",
    )
    slices = frame_slices(panning, 1, settings=settings)
    assert slices.blurred
    streak = render_slices(slices, settings).xyz[16, :, 1]
    sharp = render_compiled(slices.scenes[0], replace(settings, aa_threshold=None)).xyz[16, :, 1]
    assert np.count_nonzero(streak > 0.01) > 1.5 * np.count_nonzero(sharp > 0.01)
