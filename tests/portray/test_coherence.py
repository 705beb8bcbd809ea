"""portray.coherence: a sequence rendered with frame-to-frame coherence
gives every frame bit for bit as it renders alone (the core's random
scenes are crates/portray-core/tests/coherence.rs; here the Python path:
per-frame planning and spectra, a camera that stops, a light that
changes, glass and a mirror)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import portray
from portray.coherence import SequenceRenderer, render_frame, sequence_frames

SCENE = """sequence frames 6 rate 4
camera at (expr(300 * max(0, 0.5 - t)), 500, 2500)
target at (0, 200, 0)
background light gray
ambient intensity 0.2 white
light point intensity expr(2e6 * (1 + max(0, t - 1))) white at (-1500, 2000, 1500)
light point intensity 1e6 light orange at (1500, 1500, 1500)
object is dull white block at (0, -20, 0) scale (2000, 20, 2000)
object is smoothest shiniest sphere at (-500, 200, -300) scale (200, 200, 200)
object is smoothest shiniest trans(1000, 1.5) white block at (400, 120, 0) scale (120, 120, 120)
object is dull red sphere at (expr(-800 + 400 * t), 100, 500) scale (100, 100, 100)
object is dull smooth light blue cylinder at (900, 300, -600) scale (300, 80, 80) rotate (0, 0, 90)
"""


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    path = tmp_path / "moving.scn"
    path.write_text(SCENE)
    return path


def _bits(xyz: np.ndarray) -> np.ndarray:
    return xyz.view(np.uint32)


def test_every_frame_is_the_frame_rendered_alone(scene: Path) -> None:
    settings = portray.RenderSettings(width=40, height=30, tile_size=8)
    renderer = SequenceRenderer(scene, settings=settings)
    assert renderer.frames == sequence_frames(scene) == [1, 2, 3, 4, 5, 6]
    results = list(renderer)
    for result in results:
        alone = render_frame(scene, result.frame, settings)
        assert np.array_equal(_bits(result.xyz), _bits(alone.xyz)), result.frame
        assert np.array_equal(result.white, alone.white)
    # The camera moves until t = 0.5 (frames 1 to 3: every pixel), then
    # stands; the light grows from t = 1 (frame 5 on: every lit pixel).
    assert [result.whole for result in results] == [True, True, True, False, False, False]
    assert 0 < results[3].traced_pixels < 40 * 30
    assert all(not result.world_reused for result in results)


def test_frames_may_be_chosen_and_a_still_scene_is_traced_once(tmp_path: Path) -> None:
    path = tmp_path / "still.scn"
    path.write_text("sequence frames 5 rate 2\nobject is white sphere at (0, 0, 0)\n")
    settings = portray.RenderSettings(width=12, height=12)
    renderer = SequenceRenderer(path, [2, 4, 5], settings)
    results = list(renderer)
    assert [result.frame for result in results] == [2, 4, 5]
    assert [result.traced_pixels for result in results] == [144, 0, 0]
    assert all(result.world_reused for result in results[1:])
    alone = render_frame(path, 5, settings)
    assert np.array_equal(_bits(results[-1].xyz), _bits(alone.xyz))
    with pytest.raises(ValueError, match="every frame of the sequence is rendered"):
        renderer.render_next()
