"""Every malformed scene gives one clear SceneError naming file, line and
column, what was found and what was expected; the CLI exits 1 and writes
no .csd (and leaves an earlier one untouched)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

import portray

if TYPE_CHECKING:
    from conftest import Cli

GOOD = "object is sphere at (0, 0, 0)\n"


def error_of(text: str) -> portray.SceneError:
    with pytest.raises(portray.SceneError) as caught:
        portray.loads(text, name="t.scn")
    return caught.value


CASES = [
    # (name, text, line, column, words the message must contain)
    (
        "unclosed comment",
        "camera at (0,0,1)\n  /* never closed",
        2,
        3,
        ["'/*'", "never closed", "expected '*/'"],
    ),
    (
        "unclosed parenthesis",
        "object is (sphere at (0,0,0) +\n cone at (0,0,0)\n",
        2,
        17,
        ["found the end of the file, expected ')'", "the '(' at line 1, column 11 is not closed"],
    ),
    (
        "unclosed point",
        "camera at (0, 0, 1\nobject is sphere at (0,0,0)",
        2,
        1,
        ["found the keyword 'object', expected ')'", "the '(' at line 1, column 11 is not closed"],
    ),
    (
        "unknown class",
        "object is red sphre at (0,0,0)",
        1,
        15,
        ["unknown class 'sphre'", "expected a built-in primitive", "did you mean 'sphere'?"],
    ),
    (
        "keyword as class name",
        "class blue is sphere at (0,0,0)",
        1,
        7,
        ["found the keyword 'blue', expected a class name", "keywords cannot be class names"],
    ),
    (
        "keyword as instance",
        "object is at (0,0,0)",
        1,
        11,
        ["found the keyword 'at', expected an attribute", "or a class name"],
    ),
    (
        "colour words out of order",
        "object is vivid very light red sphere at (0,0,0)",
        1,
        17,
        ["found the keyword 'very', expected a hue name (red, orange"],
    ),
    (
        "modifier on black",
        "background light black",
        1,
        12,
        ["found 'light' before 'black'", "black takes no value or saturation name"],
    ),
    (
        "saturation on white",
        "object is vivid white sphere at (0,0,0)",
        1,
        11,
        ["white takes no value or saturation name"],
    ),
    ("saturation on gray", "background grayish gray", 1, 12, ["gray has no saturation"]),
    (
        "spot angle zero",
        "light spot(1, 0) intensity 1 white at (0,0,1) toward (0,0,0)",
        1,
        15,
        ["found the spot angle 0, expected an angle from 1 to 89 degrees"],
    ),
    (
        "spot angle 90",
        "light spot(1, 90) intensity 1 white at (0,0,1) toward (0,0,0)",
        1,
        15,
        ["spot angle 90", "1 to 89"],
    ),
    (
        "spot without toward",
        "light spot(1, 45) intensity 1 white at (0,0,1)",
        1,
        47,
        ["a spot light needs a direction", "expected 'toward (x, y, z)'"],
    ),
    (
        "point with toward",
        "light point intensity 1 white at (0,0,1) toward (0,0,0)",
        1,
        49,
        ["a point light", "takes no 'toward'"],
    ),
    (
        "zero scale",
        "object is sphere at (0,0,0) scale (1, 0, 1)",
        1,
        39,
        ["found 0 for a scale factor, expected a number greater than 0"],
    ),
    (
        "negative scale",
        "object is sphere at (0,0,0) scale (1, 1, -2)",
        1,
        42,
        ["found -2 for a scale factor, expected a number greater than 0"],
    ),
    (
        "non-finite number",
        "camera at (0, 1e400, 1)",
        1,
        15,
        ["1e400", "too large for a 64-bit float", "expected a finite number"],
    ),
    (
        "trans zero half-distance",
        "object is trans(0, 1.5) red sphere at (0,0,0)",
        1,
        17,
        ["found 0 for the half-distance of 'trans', expected a number greater than 0"],
    ),
    (
        "trans index below 1",
        "object is trans(100, 0.9) red sphere at (0,0,0)",
        1,
        22,
        ["found the refractive index 0.9, expected an index of at least 1"],
    ),
    (
        "trans without colour",
        "object is trans(100, 1.5) sphere at (0,0,0)",
        1,
        27,
        ["found 'sphere', expected a colour"],
    ),
    (
        "hsv out of range",
        "background hsv(0.5, 1.5, 1)",
        1,
        21,
        ["found the saturation 1.5, expected a number from 0 to 1"],
    ),
    (
        "three-way solid",
        "object is sphere at (0,0,0) + cone at (0,0,0) + block at (0,0,0)",
        1,
        47,
        ["found '+'", "a solid joins at most two primitives", "(a + b) + c"],
    ),
    (
        "repeated attribute kind",
        "object is shiny dull sphere at (0,0,0)",
        1,
        17,
        ["second shininess attribute 'dull'", "the first, 'shiny', is at line 1, column 11"],
    ),
    (
        "camera equal to target",
        "target at (1, 2, 3)\ncamera at (1, 2, 3)",
        2,
        1,
        [
            "camera and the target are both at (1, 2, 3)",
            "expected a target different from the camera",
        ],
    ),
    ("camera equal to default target", "camera at (0, 0, 0)", 1, 1, ["both at (0, 0, 0)"]),
    (
        "second camera",
        "camera at (1,1,1)\ncamera at (2,2,2)",
        2,
        1,
        ["second camera statement (the first is at t.scn:1:1)"],
    ),
    (
        "class redefined",
        "class a is sphere at (0,0,0)\nclass A is cone at (0,0,0)",
        2,
        7,
        ["class 'A' is already defined at t.scn:1:7"],
    ),
    (
        "built-in redefined",
        "class sphere is cone at (0,0,0)",
        1,
        7,
        ["built-in primitive 'sphere'"],
    ),
    ("zero focal length", "focal length 0", 1, 14, ["found 0 for the focal length"]),
    ("zero fog", "fog 0", 1, 5, ["found 0 for the fog distance"]),
    (
        "stray character",
        "camera at (0,0,1) ; ",
        1,
        19,
        ["found the character ';'", "expected a token"],
    ),
    ("control character", "camera\x00 at (0,0,1)", 1, 7, ["U+0000", "control"]),
    ("unclosed string", 'include "abc', 1, 9, ["string that is never closed"]),
    (
        "misspelt keyword",
        "camrea at (0,0,1)",
        1,
        1,
        ["found 'camrea', expected a statement", "did you mean 'camera'?"],
    ),
    (
        "long token",
        "object is " + "x" * 3_000_000 + " at (0,0,0)",
        1,
        11,
        ["token of 3000000 bytes", "at most 256 bytes"],
    ),
    ("long number", "fog " + "9" * 5_000_000, 1, 5, ["token of 5000000 bytes"]),
]


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [case[1:] for case in CASES],
    ids=[case[0] for case in CASES],
)
def test_bad_scene_is_reported_where_it_is(
    text: str, line: int, column: int, words: list[str]
) -> None:
    error = error_of(text)
    assert (error.file, error.line, error.column) == ("t.scn", line, column), str(error)
    assert str(error).startswith(f"t.scn:{line}:{column}: ")
    for word in words:
        assert word in error.problem, (word, error.problem)
    assert "\n" not in str(error)


def test_binary_garbage(tmp_path: Path) -> None:
    path = tmp_path / "garbage.scn"
    path.write_bytes(b"camera at (0,0,1)\nfog 3 \x89PNG\r\n\x1a\n\x00\xff\xfe")
    with pytest.raises(portray.SceneError) as caught:
        portray.load(path)
    error = caught.value
    assert (error.line, error.column) == (2, 7)
    assert "0x89" in error.problem and "not UTF-8" in error.problem


def test_valid_utf8_binary_garbage() -> None:
    error = error_of("\x01\x02\x03garbage")
    assert (error.line, error.column) == (1, 1)
    assert "U+0001" in error.problem


def write_chain(tmp_path: Path, depth: int) -> Path:
    """main.scn includes level1.inc, which includes level2.inc, ..."""
    for level in range(1, depth + 1):
        body = f'include "level{level + 1}.inc"\n' if level < depth else GOOD
        (tmp_path / f"level{level}.inc").write_text(f"/* level {level} */\n{body}")
    main = tmp_path / "main.scn"
    main.write_text('camera at (0, 0, 10)\ninclude "level1.inc"\n')
    return main


def test_four_include_levels_are_allowed(tmp_path: Path) -> None:
    scene = portray.load(write_chain(tmp_path, 4))
    assert len(scene.objects) == 1
    assert [path.name for path in scene.includes] == [f"level{i}.inc" for i in range(1, 5)]


def test_a_fifth_include_level_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(portray.SceneError) as caught:
        portray.load(write_chain(tmp_path, 5))
    error = caught.value
    assert error.file.endswith("level4.inc") and (error.line, error.column) == (2, 1)
    assert "at most 4 levels" in error.problem and "level 5" in error.problem
    assert "main.scn -> " in error.problem and error.problem.endswith("level5.inc)")
    # The chain of include statements, innermost first.
    assert [(Path(f).name, line) for f, line, _ in error.included_from] == [
        ("level3.inc", 2),
        ("level2.inc", 2),
        ("level1.inc", 2),
        ("main.scn", 2),
    ]
    assert "in the file included from" in str(error)


def include_error(
    tmp_path: Path, files: dict[str, str], main_text: str
) -> tuple[Path, portray.SceneError]:
    """main.scn (``main_text``) loaded beside ``files`` (paths relative to
    it, and their text): the file's path and the error it gives."""
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    main = tmp_path / "main.scn"
    main.write_text(main_text)
    with pytest.raises(portray.SceneError) as caught:
        portray.load(main)
    return main, caught.value


def test_include_cycle(tmp_path: Path) -> None:
    files = {"a.inc": 'include "sub/b.inc"\n', "sub/b.inc": '\n  include "../a.inc"\n'}
    main, error = include_error(tmp_path, files, 'include "a.inc"\n')
    assert error.file.endswith("sub/b.inc") and (error.line, error.column) == (2, 3)
    assert error.problem.startswith("include cycle: ")
    chain = [main, tmp_path / "a.inc", tmp_path / "sub" / "b.inc", tmp_path / "a.inc"]
    assert error.problem == "include cycle: " + " -> ".join(map(str, chain))


def test_self_include(tmp_path: Path) -> None:
    _, error = include_error(tmp_path, {}, 'include "main.scn"\n')
    assert "include cycle" in str(error)


def test_missing_include(tmp_path: Path) -> None:
    files = {"a.inc": 'fog 10\n\ninclude "nowhere.inc"\n'}
    _, error = include_error(tmp_path, files, 'include "a.inc"\n')
    assert error.file.endswith("a.inc") and (error.line, error.column) == (3, 1)
    assert 'cannot read the include file "nowhere.inc"' in error.problem
    assert "no such file" in error.problem
    assert [Path(f).name for f, _, _ in error.included_from] == ["main.scn"]


def test_error_inside_an_included_file_names_the_chain(tmp_path: Path) -> None:
    files = {"lib/bad.inc": "object is sphere at (0, 0)\n"}
    main, error = include_error(tmp_path, files, '\n\ninclude "lib/bad.inc"\n')
    assert error.file == str(tmp_path / "lib" / "bad.inc")
    assert (error.line, error.column) == (1, 26)
    assert error.included_from == [(str(main), 3, 1)]


def test_include_relative_to_the_including_file(tmp_path: Path) -> None:
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "a.inc").write_text('include "b.inc"\n')
    (tmp_path / "lib" / "b.inc").write_text("fog 77\n")
    main = tmp_path / "main.scn"
    main.write_text('include "lib/a.inc"\n')
    assert portray.load(main).fog == 77


# --- the command line: exit 1, message on stderr, nothing written ----------


@pytest.mark.parametrize("case", [CASES[0], CASES[3], CASES[16], CASES[23]], ids=lambda c: c[0])
def test_cli_reports_and_writes_nothing(tmp_path: Path, case: tuple, cli: Cli) -> None:  # type: ignore[type-arg]
    _, text, line, column, _ = case
    scene = tmp_path / "bad.scn"
    scene.write_text(text)
    result = cli("compile", str(scene))
    assert result.returncode == 1
    assert result.stdout == ""
    assert result.stderr.startswith(f"portray: error: {scene}:{line}:{column}: ")
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "bad.csd").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.scn"], "no temporary file left"


def test_cli_keeps_the_previous_csd_when_the_scene_breaks(tmp_path: Path, cli: Cli) -> None:
    scene = tmp_path / "s.scn"
    scene.write_text(GOOD)
    assert cli("compile", str(scene)).returncode == 0
    csd = tmp_path / "s.csd"
    before = csd.read_bytes()
    scene.write_text(GOOD + "object is")
    result = cli("compile", str(scene))
    assert result.returncode == 1 and "end of the file" in result.stderr
    assert csd.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csd", "s.scn"]


def test_cli_missing_scene(tmp_path: Path, cli: Cli) -> None:
    result = cli("compile", str(tmp_path / "nothing.scn"))
    assert result.returncode == 1
    assert (
        result.stderr
        == f"portray: error: {tmp_path / 'nothing.scn'}: cannot read the scene file: no such file\n"
    )
