"""The same image for any thread count and tile size, for a scene moved
far away or scaled up or down, and no speckle where the glass8 liquid
shares its surface with the glass."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from portray.compiler import compiled_scene
from portray.rendering import RenderSettings, render_compiled

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def delta_e_2000(xyz_a: np.ndarray, xyz_b: np.ndarray, white: np.ndarray) -> np.ndarray:
    import colour

    illuminant = colour.XYZ_to_xy(white)
    lab_a = colour.XYZ_to_Lab(xyz_a / white[1], illuminant)
    lab_b = colour.XYZ_to_Lab(xyz_b / white[1], illuminant)
    return np.asarray(colour.delta_E(lab_a, lab_b, method="CIE 2000"))


def test_same_image_for_any_thread_count_and_tile_size() -> None:
    compiled = compiled_scene(SCENES / "glass8.scn")
    base = RenderSettings(width=96, height=80, aa_threshold=0.02, aa_depth=2)
    reference = render_compiled(
        compiled, RenderSettings(**{**base.__dict__, "threads": 1, "tile_size": 16})
    )
    for threads, tile in [(2, 16), (2, 7), (3, 1), (1, 97)]:
        other = render_compiled(
            compiled, RenderSettings(**{**base.__dict__, "threads": threads, "tile_size": tile})
        )
        assert np.array_equal(reference.xyz, other.xyz), (threads, tile)
        # Corner rays on tile edges are traced once per tile, so only the
        # primary-ray count may differ between tilings.
        assert other.counters["refined_pixels"] == reference.counters["refined_pixels"]


@pytest.mark.parametrize(
    ("scale", "rotate", "translate"),
    [
        (1.0, (0, 0, 0), (1e6, -1e6, 1e6)),
        (1.0, (0, 0, 0), (1e7, -1e7, 1e7)),
        (1e-3, (0, 0, 0), (0, 0, 0)),
        (1e-4, (0, 0, 0), (0, 0, 0)),
        (1e4, (0, 0, 0), (0, 0, 0)),
        (1e5, (0, 0, 0), (0, 0, 0)),
        (1e-9, (0, 0, 0), (0, 0, 0)),
        (1e9, (0, 0, 0), (0, 0, 0)),
        (1.0, (0, 90, 0), (0, 0, 0)),
        # Any angle about the vertical: the camera's up rule (world +Y)
        # turns with it, so the picture must not change.
        (1.0, (0, 37.3, 0), (0, 0, 0)),
        (1.0, (0, -123.45, 0), (0, 0, 0)),
        (1e-4, (0, 200.5, 0), (1e6, 1e6, -1e6)),
        (1e5, (0, 71, 0), (-1e7, 1e7, 1e7)),
    ],
    ids=[
        "translated-1e6",
        "translated-1e7",
        "scaled-1e-3",
        "scaled-1e-4",
        "scaled-1e4",
        "scaled-1e5",
        "scaled-1e-9",
        "scaled-1e9",
        "rotated-90",
        "rotated-37.3",
        "rotated--123.45",
        "scaled-turned-moved",
        "scaled-up-turned-moved",
    ],
)
def test_moved_scene_renders_the_same(scale: float, rotate: tuple, translate: tuple) -> None:  # type: ignore[type-arg]
    compiled = compiled_scene(SCENES / "glass8.scn")
    settings = RenderSettings(width=96, height=96)
    original = render_compiled(compiled, settings)
    moved = render_compiled(compiled.transformed(scale, rotate, translate), settings)
    difference = delta_e_2000(original.xyz, moved.xyz, original.white)
    assert difference.mean() < 0.5
    assert difference.max() < 5.0


def test_no_speckle_where_liquid_and_glass_share_a_surface() -> None:
    # Speckle is isolated pixels unlike all their neighbours. Count them over
    # the orange liquid, which is seen through its cone shared with the glass,
    # away from the liquid's outline.
    compiled = compiled_scene(SCENES / "glass8.scn")
    result = render_compiled(compiled, RenderSettings(width=256, height=256, aa_threshold=None))
    x, y, z = (result.xyz[..., k].astype(float) for k in range(3))
    liquid = (x - z) > 0.08
    for _ in range(2):  # erode twice: the interior only
        liquid &= np.roll(liquid, 1, 0) & np.roll(liquid, -1, 0)
        liquid &= np.roll(liquid, 1, 1) & np.roll(liquid, -1, 1)
    assert liquid.sum() > 100, "the liquid covers a good part of the glass"
    neighbours = np.stack(
        [np.roll(np.roll(y, dr, 0), dc, 1) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
    )
    unlike_all = np.abs(y[None] - neighbours).min(axis=0) > 0.02
    assert int((unlike_all & liquid).sum()) == 0
