"""Time in the scene language through Python: frames compile from the ``.scn``
and a scene without time gives the same ``.csd`` at every frame."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from portray.compiler import compile_scene
from portray.errors import SceneError
from portray.scene.loader import Sequence, check_frames, compile_frame

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.mark.parametrize("name", ["glass8.scn", "spotlit.scn", "everything.scn"])
def test_a_scene_without_time_is_the_same_csd_at_any_frame(tmp_path: Path, name: str) -> None:
    shutil.copytree(SCENES, tmp_path / "scenes")
    scene = tmp_path / "scenes" / name
    plain = compile_scene(scene, force=True).csd.read_bytes()
    sequence = Sequence(frames=10, rate=24.0)
    framed = compile_scene(scene, frame=7, sequence=sequence).csd
    assert framed.name == name.replace(".scn", ".0007.csd")
    assert framed.read_bytes() == plain
    assert not compile_frame(scene, 1).animated


def test_frames_move_and_an_error_names_its_frame(tmp_path: Path) -> None:
    scene = tmp_path / "drop.scn"
    scene.write_text(
        "sequence frames 4 rate 1 shutter 90\n"
        "object is sphere at spline(0: (0, 10, 0), 3: (0, 0, 0)) scale (expr(1 + t), 1, 1)\n"
    )
    first = compile_frame(scene, 1)
    assert first.sequence == Sequence(frames=4, rate=1.0, shutter=90.0)
    assert first.animated
    assert compile_frame(scene, 4).scene.to_dict() != first.scene.to_dict()
    with pytest.raises(SceneError, match=r"expected a frame from 1 to 4"):
        compile_frame(scene, 5)
    scene.write_text("sequence frames 4 rate 1\nfocal length expr(3 - t)\n")
    with pytest.raises(SceneError, match=r"drop.scn:2:14: .* \(at frame 4, t = 3 s\)$"):
        check_frames(scene)
