"""Scenes at the edges of sense: an index-matched body is invisible, and a
camera inside glass, a light inside a solid, and the narrowest and widest
spot lights give a sensible image, never a crash or a NaN."""

from __future__ import annotations

import numpy as np
import pytest

import portray
from portray.errors import SceneError
from portray.rendering import RenderSettings

ROOM = """camera at (0, 0, 10)
light point intensity 100 white at (3, 4, 10)
light beam intensity 0.5 white at (0, 1, 1) toward (0, 0, 0)
object is red block at (0, 0, -3) scale (8, 8, 0.5)
"""
SETTINGS = RenderSettings(width=64, height=64)


def render(text: str) -> np.ndarray:
    xyz: np.ndarray = portray.render_text(text, SETTINGS).xyz
    assert np.isfinite(xyz).all() and (xyz >= 0).all()
    return xyz


@pytest.mark.parametrize(
    "body",
    [
        "sphere at (0, 0, 0) scale (1.5, 1.5, 1.5)",
        "block at (0, 0, 0) - shiniest smoothest trans(1e300, 1.0) white sphere at (1, 1, 1)",
        "cylinder at (-1, 0, 0) scale (2, 1, 1) rotate (0, 30, 10)",
    ],
)
def test_an_index_matched_body_is_invisible(body: str) -> None:
    # Index 1, no absorption, all of it transmitted (K_S = 1, K_D = 0):
    # no reflection, no highlight, no bending, no shadow.
    matched = render(ROOM + f"object is shiniest smoothest trans(1e300, 1.0) white {body}\n")
    assert np.array_equal(matched, render(ROOM))


def test_a_rough_index_matched_body_is_invisible_to_rounding() -> None:
    matched = render(ROOM + "object is shiniest rough trans(1e300, 1.0) white cone at (0, 0, 0)\n")
    assert np.abs(matched - render(ROOM)).max() < 0.005


def test_a_camera_inside_glass_sees_through_it() -> None:
    inside = render(
        ROOM + "object is smoothest shiniest trans(1000, 1.5) white sphere at "
        "(0, 0, 10) scale (2, 2, 2)\n"
    )
    outside = render(ROOM)
    # The wall is still there, seen through the glass (less light, bent).
    assert inside.mean() > 0.2 * outside.mean()


def test_a_light_inside_a_solid_lights_nothing_outside() -> None:
    shut = render(
        "camera at (0, 0, 10)\nambient intensity 0 white\n"
        "light point intensity 100 white at (0, 0, 0)\n"
        "object is white sphere at (0, 0, 0)\n"
        "object is white block at (0, 0, -3) scale (8, 8, 0.5)\n"
    )
    assert shut.max() == 0.0


@pytest.mark.parametrize("angle", [1, 89])
def test_the_narrowest_and_widest_spots(angle: int) -> None:
    lit = render(
        f"camera at (0, 0, 10)\nambient intensity 0 white\n"
        f"light spot(1, {angle}) intensity 100 white at (0, 0, 5) toward (0, 0, 0)\n"
        "object is white block at (0, 0, -1) scale (20, 20, 0.5)\n"
    )
    share = float((lit[..., 1] > 0).mean())
    # 1 degree: a small disc of light; 89 degrees: the whole wall in view.
    assert (0 < share < 0.05) if angle == 1 else share > 0.99


@pytest.mark.parametrize("angle", ["0", "90", "0.5"])
def test_spots_outside_one_to_89_degrees_are_scene_errors(angle: str) -> None:
    with pytest.raises(SceneError, match=r"1 to 89|angle"):
        portray.render_text(
            f"light spot(1, {angle}) intensity 1 white at (0, 0, 5) toward "
            "(0, 0, 0)\nobject is sphere at (0, 0, 0)\n",
            SETTINGS,
        )
