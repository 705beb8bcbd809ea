"""The shipped example scenes compile and, together, use every statement,
attribute and colour word of the language."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import portray

SCENES = Path(__file__).resolve().parents[2] / "scenes"
FILES = sorted([*SCENES.glob("*.scn"), *SCENES.glob("**/*.inc")])

KEYWORDS = [
    "include",
    "background",
    "target",
    "camera",
    "focal",
    "length",
    "ambient",
    "intensity",
    "light",
    "fill",
    "point",
    "beam",
    "spot",
    "toward",
    "at",
    "fog",
    "object",
    "is",
    "class",
    "scale",
    "rotate",
    "trans",
    "pure",
    "hsv",
    "very",
    "medium",
    "dark",
    "vivid",
    "strong",
    "moderate",
    "grayish",
    "red",
    "orange",
    "brown",
    "yellow",
    "green",
    "blue",
    "purple",
    "gray",
    "black",
    "white",
    "shiniest",
    "shinier",
    "shiny",
    "dull",
    "duller",
    "dullest",
    "smoothest",
    "smoother",
    "smooth",
    "rough",
    "rougher",
    "roughest",
    "aperture",
    "focus",
    "rectangle",
    "glossy",
]


def words_used() -> set[str]:
    text = "\n".join(path.read_text() for path in FILES)
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.DOTALL)
    return {word.lower() for word in re.findall(r"[A-Za-z][A-Za-z0-9_]*", text)}


def test_examples_use_every_keyword() -> None:
    missing = sorted(set(KEYWORDS) - words_used())
    assert missing == []


def test_examples_use_every_operator_and_primitive() -> None:
    text = "\n".join(path.read_text() for path in FILES)
    for symbol in "+-&":
        assert re.search(rf"\)\s*\{symbol}|\d\)\s*\{symbol}", text), symbol
    assert {"sphere", "cylinder", "cone", "block"} <= words_used()
    assert "very light" in text and "very dark" in text


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.scn")), ids=lambda path: path.name)
def test_example_compiles(path: Path) -> None:
    scene = portray.load(path)
    assert scene.objects
    assert all(primitive.bounds is not None for primitive in scene.primitives)
