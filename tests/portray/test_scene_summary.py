"""``CompiledScene.summary``, which ``portray plan`` and ``render --explain``
read instead of ``to_dict``: the same values, without a Python value for
every primitive."""

from __future__ import annotations

from pathlib import Path

import pytest

from portray.compiler import compiled_scene

SCENES = sorted((Path(__file__).parents[2] / "scenes").glob("*.scn"))


@pytest.mark.parametrize("scene", SCENES, ids=[path.stem for path in SCENES])
def test_the_summary_is_the_scene_without_its_objects(scene: Path, tmp_path: Path) -> None:
    copy = tmp_path / scene.name
    copy.write_text(scene.read_text())
    for include in scene.parent.glob("lib/*"):
        (tmp_path / "lib").mkdir(exist_ok=True)
        (tmp_path / "lib" / include.name).write_bytes(include.read_bytes())
    compiled = compiled_scene(copy)
    whole = compiled.to_dict()
    assert whole.pop("objects")
    assert compiled.summary() == whole
