"""Input a hostile or careless user might give: deep nesting, exploding
classes, odd files and file names. Each gets a clear error, never a crash,
a hang or lost data."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

import portray
from portray.compiler import compile_scene

if TYPE_CHECKING:
    from conftest import Cli


def error_of(text: str) -> portray.SceneError:
    with pytest.raises(portray.SceneError) as caught:
        portray.loads(text, name="t.scn")
    return caught.value


def test_deep_parentheses_are_refused() -> None:
    depth = 10_000
    text = "object is " + "(sphere at (0,0,0) + " * depth + "sphere at (0,0,0)" + ")" * depth
    error = error_of(text)
    assert "nested 201 deep" in error.problem and "at most 200" in error.problem


def test_nesting_within_the_limit_compiles() -> None:
    depth = 150
    text = "object is " + "(sphere at (0,0,0) + " * depth + "sphere at (0,0,0)" + ")" * depth
    (tree,) = portray.loads(text).objects
    assert sum(1 for _ in portray.scene.model.leaves(tree)) == depth + 1


def test_doubling_classes_stop_before_memory_runs_out() -> None:
    lines = ["class c0 is sphere at (0,0,0) + sphere at (1,0,0)"]
    lines += [f"class c{i} is c{i - 1} at (0,0,0) + c{i - 1} at (1,0,0)" for i in range(1, 40)]
    error = error_of("\n".join(lines))
    assert error.line == 21 and "expands to 2097152 primitives" in error.problem


def test_long_class_chains_are_limited_in_depth() -> None:
    lines = ["class c0 is sphere at (0,0,0)"]
    lines += [f"class c{i} is c{i - 1} at (0,0,0) + sphere at (1,0,0)" for i in range(1, 400)]
    error = error_of("\n".join(lines))
    assert "257 levels deep" in error.problem and "at most 256" in error.problem


def test_light_colour_black_is_refused() -> None:
    error = error_of("light point intensity 1 black at (0,0,1)")
    assert "black would become white" in error.problem
    assert (error.line, error.column) == (1, 25)


@pytest.mark.parametrize(
    ("text", "column", "words"),
    [
        ("fog -5", 5, "a negative number is not allowed here"),
        ("ambient intensity -0.3 white", 19, "a negative number is not allowed here"),
        ("camera at (+1, 0, 1)", 12, "numbers take no '+' sign"),
    ],
)
def test_signs_get_the_right_hint(text: str, column: int, words: str) -> None:
    error = error_of(text)
    assert error.column == column and words in error.problem
    assert "at most two primitives" not in error.problem


def test_overflowing_placement_is_reported_at_the_scale() -> None:
    # Each number within the 1e30 limit, the box they give beyond it.
    error = error_of("object is sphere at (1e30, 0, 0) scale (1e30, 1, 1)")
    assert (error.line, error.column) == (1, 40)
    assert "beyond the 1e30 the tracer can represent" in error.problem


def test_line_endings_and_byte_order_mark() -> None:
    for newline in ["\n", "\r\n", "\r"]:
        error = error_of(newline.join(["camera at (0,0,1)", "fog 1", "fog x"]))
        assert (error.line, error.column) == (3, 5), repr(newline)
    error = error_of("\ufeffcamera at (0,0,1) fog")
    assert (error.line, error.column) == (1, 22)


def test_invisible_characters_are_named_by_code_point() -> None:
    assert "U+200B" in error_of("camera\u200b at (0,0,1)").problem
    assert "'é' (U+00E9)" in error_of("camera é").problem


@pytest.mark.parametrize("name", ['"a\nb.inc"', '"a\x00b.inc"', '""'])
def test_include_names_with_control_characters(tmp_path: Path, name: str) -> None:
    main = tmp_path / "main.scn"
    main.write_text(f"include {name}\n")
    with pytest.raises(portray.SceneError, match=r"control character|empty include"):
        portray.load(main)


def test_include_of_special_files(tmp_path: Path) -> None:
    main = tmp_path / "main.scn"
    (tmp_path / "folder").mkdir()
    os.mkfifo(tmp_path / "pipe.inc")
    for target, reason in [
        ("/dev/zero", "not a regular file"),
        ("pipe.inc", "not a regular file"),
        ("folder", "directory"),
    ]:
        main.write_text(f'include "{target}"\n')
        with pytest.raises(portray.SceneError, match=reason):
            portray.load(main)


def test_scene_paths_that_are_not_files(tmp_path: Path, cli: Cli) -> None:
    os.symlink(tmp_path / "loop", tmp_path / "loop")
    for path, words in [
        ("", "expected the name"),
        (".", "expected the name"),
        ("/", "expected the name"),
        (str(tmp_path), "it is a directory"),
        (str(tmp_path / "loop"), ""),
    ]:
        result = cli("compile", path)
        assert result.returncode == 1, path
        assert result.stderr.startswith("portray: error: ") and words in result.stderr, (
            result.stderr
        )
        assert "internal error" not in result.stderr and "Traceback" not in result.stderr


def test_non_ascii_file_names(tmp_path: Path) -> None:
    (tmp_path / "ünï").mkdir()
    (tmp_path / "ünï" / "x.inc").write_text("fog 9\n")
    scene = tmp_path / "café.scn"
    scene.write_text('include "ünï/x.inc"\nobject is sphere at (0,0,0)\n')
    result = compile_scene(scene)
    assert result.compiled
    assert portray.load(result.csd).fog == 9
    assert not compile_scene(scene).compiled, "fresh on the second run"


def test_output_never_overwrites_a_source(tmp_path: Path, cli: Cli) -> None:
    (tmp_path / "i.inc").write_text("fog 3\n")
    scene = tmp_path / "m.scn"
    scene.write_text('include "i.inc"\n')
    for output in ["i.inc", "m.scn"]:
        result = cli("compile", str(scene), "-o", str(tmp_path / output))
        assert result.returncode == 1 and "overwrite" in result.stderr
    assert (tmp_path / "i.inc").read_text() == "fog 3\n"
    assert (tmp_path / "m.scn").read_text() == 'include "i.inc"\n'


def test_output_through_a_symbolic_link_writes_its_target(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "s.scn"
    scene.write_text("fog 1\n")
    (tmp_path / "real").mkdir()
    os.symlink(tmp_path / "real" / "s.csd", tmp_path / "link.csd")
    assert cli("compile", str(scene), "-o", str(tmp_path / "link.csd")).returncode == 0
    assert (tmp_path / "link.csd").is_symlink()
    assert (tmp_path / "real" / "s.csd").read_text().startswith("V portray-csd 1")


def test_output_to_a_device_is_refused(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "s.scn"
    scene.write_text("fog 1\n")
    result = cli("compile", str(scene), "-o", "/dev/full")
    assert result.returncode == 1 and "not a regular file" in result.stderr


def test_blank_and_whitespace_lines_in_a_csd_are_ignored(tmp_path: Path) -> None:
    scene = tmp_path / "s.scn"
    scene.write_text("object is sphere at (0,0,0)\n")
    csd = compile_scene(scene).csd
    lines = csd.read_text().splitlines()
    csd.write_text("\n".join([lines[0], "", "   ", *lines[1:]]) + "\n")
    assert portray.load(csd).objects
    assert not compile_scene(scene).compiled, "still fresh"
