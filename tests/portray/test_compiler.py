"""PRCOMP's freshness rule: a .csd is rewritten only when it is missing, or
older than its .scn or any file the .scn includes (report 6.2)."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import pytest

import portray
from portray.compiler import compile_scene, csd_path_for, staleness

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture
def project(tmp_path: Path) -> Path:
    shutil.copytree(SCENES, tmp_path / "scenes", ignore=shutil.ignore_patterns("*.csd"))
    return tmp_path / "scenes"


def age(path: Path, seconds: float) -> None:
    """Sets a file's modification time to `seconds` before now."""
    moment = time.time_ns() - int(seconds * 1e9)
    os.utime(path, ns=(moment, moment))


def test_compiles_when_missing_then_reuses(project: Path) -> None:
    scene = project / "everything.scn"
    first = compile_scene(scene)
    assert first.compiled and first.csd == project / "everything.csd"
    assert "does not exist" in first.reason
    second = compile_scene(scene)
    assert not second.compiled
    assert staleness(scene, first.csd) is None


def test_recompiles_when_the_scene_is_newer(project: Path) -> None:
    scene = project / "glass8.scn"
    csd = compile_scene(scene).csd
    age(csd, 10)
    age(scene, 5)
    result = compile_scene(scene)
    assert result.compiled and "glass8.scn is newer than" in result.reason


def test_recompiles_when_an_include_is_newer(project: Path) -> None:
    scene = project / "everything.scn"
    csd = compile_scene(scene).csd
    age(csd, 10)
    age(scene, 20)
    age(project / "lib" / "furniture.inc", 20)
    age(project / "lib" / "leg.inc", 5)
    result = compile_scene(scene)
    assert result.compiled and "leg.inc is newer than" in result.reason


def test_recompiles_when_an_include_disappears(project: Path) -> None:
    scene = project / "everything.scn"
    compile_scene(scene)
    (project / "lib" / "leg.inc").rename(project / "lib" / "moved.inc")
    reason = staleness(scene, csd_path_for(scene))
    assert reason is not None and "no longer exists" in reason
    with pytest.raises(portray.SceneError, match=r"leg\.inc"):
        compile_scene(scene)


def test_recompiles_a_csd_from_another_scene_or_version(project: Path) -> None:
    out = project / "out.csd"
    compile_scene(project / "glass8.scn", out)
    result = compile_scene(project / "spotlit.scn", out)
    assert result.compiled and "was not compiled from" in result.reason
    out.write_text("V portray-csd 0\n")
    assert "format version" in (staleness(project / "spotlit.scn", out) or "")


def test_output_elsewhere_records_paths_relative_to_it(project: Path) -> None:
    (project / "build").mkdir()
    out = project / "build" / "g.csd"
    compile_scene(project / "everything.scn", out)
    head = out.read_text().splitlines()[:5]
    assert "S ../everything.scn" in head and "I ../lib/furniture.inc" in head
    assert staleness(project / "everything.scn", out) is None
    scene = portray.load(out)
    assert scene.source == project / "everything.scn"
    assert scene.includes == (project / "lib" / "furniture.inc", project / "lib" / "leg.inc")


def test_force_and_refusal_to_overwrite_the_scene(project: Path) -> None:
    scene = project / "glass8.scn"
    compile_scene(scene)
    assert compile_scene(scene, force=True).compiled
    with pytest.raises(portray.PortrayError, match="overwrite the scene"):
        compile_scene(scene, scene)


def test_written_file_is_not_private(project: Path) -> None:
    csd = compile_scene(project / "glass8.scn").csd
    mask = os.umask(0)
    os.umask(mask)
    assert csd.stat().st_mode & 0o777 == 0o666 & ~mask
