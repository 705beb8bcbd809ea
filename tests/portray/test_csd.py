"""The compiled scene description: exact round trips and a reader that
rejects damage with the line it is on."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import portray
from portray import _core
from portray.compiler import compile_scene
from portray.scene.model import structure

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.mark.parametrize("name", ["glass8", "everything", "spotlit"])
def test_compile_read_compile_is_identical(tmp_path: Path, name: str) -> None:
    csd = compile_scene(SCENES / f"{name}.scn", tmp_path / f"{name}.csd").csd
    text = csd.read_text()
    again = _core.read_csd_text(text, str(csd), str(tmp_path)).to_csd(str(tmp_path))
    assert again == text
    assert portray.load(csd) == portray.load(SCENES / f"{name}.scn")


def test_glass8_csd_lines(tmp_path: Path) -> None:
    csd = compile_scene(SCENES / "glass8.scn", tmp_path / "glass8.csd").csd
    lines = csd.read_text().splitlines()
    assert lines[0] == "V portray-csd 1"
    kinds = "".join(line[0] for line in lines[1:] if line[0] != "#")
    # Glass in postfix: cone cylinder + cylinder cone cone - + + O, then
    # the liquid, the two slabs.
    assert kinds == "SCABLMMM" + "PP+PPP-++O" + "PO" + "PO" + "PO"
    assert [line.split()[1] for line in lines if line.startswith("P ")] == [
        "cone",
        "cylinder",
        "cylinder",
        "cone",
        "cone",
        "cone",
        "block",
        "block",
    ]
    scene = portray.load(csd)
    assert structure(scene.objects[0]) == "((cone + cylinder) + (cylinder + (cone - cone)))"
    assert all(line.isascii() for line in lines)


def damaged(text: str, pattern: str, replacement: str) -> str:
    result, count = re.subn(pattern, replacement, text, count=1, flags=re.MULTILINE)
    assert count == 1, pattern
    return result


def glass_text(tmp_path: Path) -> str:
    return compile_scene(SCENES / "glass8.scn", tmp_path / "glass8.csd").csd.read_text()


# Damage to glass8's compiled scene, one case a line: the line changed (a
# regular expression), what replaces it (nothing, for an empty field) and
# what the error must say (a regular expression), separated by " | ".
DAMAGE = r"""
^V portray-csd 1 | V portray-csd 9 | format version 9
^V portray-csd 1 | hello | not a compiled scene description
^C .*$ | C 0 1 2 | found 3 fields, expected 7
^C 0 1500 | C zero 1500 | found 'zero', expected a number
^B .*$ | B 0.8 nan 0.8 | found 'nan', expected a number
^B .*$ | B 0.8 1e400 0.8 | expected a finite number
^B .*$ | B 0.8 +0.5 0.8 | found '\+0.5', expected a number
^C .*$\n | \g<0>I extra.inc\n | S and I lines come right after the V line
^L beam 0 | L laser 0 | expected point, beam or spot
^M opaque | M shiny | expected opaque or transparent
^P cone 0 | P torus 0 | expected sphere, cylinder, cone or block
^P cone 0 | P cone 7 | uses material 7, but only 3 M line
^P cone 0 0 200 | P cone 0 0 300 | not the inverse
^\+ -200(?= 0 -200 200 100 200$) | + -100 | does not contain its geometry
^O -210 .*$ |  | exactly one finished CSG tree before it, found 2
^O -2000 0 -2020 .*$ |  | ends with 1 CSG node
^- .*$ |  | does not contain its geometry
^O -300.*$ | Q | unknown type 'Q'
^S .*$ | S | expected a path
"""


@pytest.mark.parametrize(
    ("pattern", "replacement", "words"),
    [tuple(case.split(" | ")) for case in DAMAGE.strip().splitlines()],
)
def test_damage_is_reported_with_its_line(
    tmp_path: Path, pattern: str, replacement: str, words: str
) -> None:
    text = damaged(glass_text(tmp_path), pattern, replacement)
    path = tmp_path / "damaged.csd"
    path.write_text(text)
    with pytest.raises(portray.CsdError) as caught:
        portray.load(path)
    error = caught.value
    assert re.search(words, error.problem), error.problem
    assert str(error).startswith(f"{path}:{error.line}: ")
    assert error.line >= 1


def test_a_larger_box_is_allowed(tmp_path: Path) -> None:
    text = damaged(
        glass_text(tmp_path), r"^O -2000 -40 -2000 2000 0 2000$", "O -2000 -40 -2000 2000 0 2000"
    )
    text = damaged(
        text, r"^(P block 2 .*) -2000 -40 -2000 2000 0 2000$", r"\1 -3000 -40 -2000 2000 0 2000"
    )
    text = text.replace("O -2000 -40 -2000 2000 0 2000", "O -3000 -40 -2000 2000 0 2000")
    path = tmp_path / "edited.csd"
    path.write_text(text)
    assert portray.load(path).objects[2].bounds[0] == -3000


def test_missing_and_non_ascii_files(tmp_path: Path) -> None:
    with pytest.raises(portray.PortrayError, match="no such file"):
        portray.load(tmp_path / "none.csd")
    (tmp_path / "bin.csd").write_bytes(b"V portray-csd 1\n\xff\n")
    with pytest.raises(portray.CsdError, match=":2: the compiled scene description is not UTF-8"):
        portray.load(tmp_path / "bin.csd")
