"""Random and mutated scene text: the compiler either succeeds or raises the
documented SceneError with a location inside the text; nothing else."""

from __future__ import annotations

import re
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import portray

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SEED_TEXTS = [path.read_text() for path in sorted(SCENES.glob("*.scn"))]
TOKENS = [
    "object",
    "is",
    "class",
    "camera",
    "target",
    "at",
    "light",
    "spot",
    "(",
    ")",
    ",",
    "+",
    "-",
    "&",
    "0",
    "1.5",
    "-3",
    "1e400",
    "sphere",
    "cone",
    "trans",
    "hsv",
    "very",
    "light",
    "red",
    "black",
    "/*",
    "*/",
    '"',
    "include",
    "fog",
    "\x00",
    "é",
    "\n",
    " ",
]


def check(text: str) -> None:
    try:
        portray.loads(text, name="fuzz.scn", directory=SCENES)
    except portray.SceneError as error:
        assert error.file.endswith((".scn", ".inc"))
        assert error.line >= 0 and error.column >= 0
        if error.file == "fuzz.scn":
            assert 1 <= error.line <= len(re.split(r"\r\n|\r|\n", text))
        assert error.problem and str(error).startswith(error.file)


@settings(max_examples=400, deadline=None)
@given(st.text(max_size=300))
def test_random_text(text: str) -> None:
    check(text)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(TOKENS), max_size=60))
def test_random_token_sequences(tokens: list[str]) -> None:
    check(" ".join(tokens))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(SEED_TEXTS),
    st.lists(
        st.tuples(
            st.integers(0, 10_000), st.integers(0, 8), st.text(max_size=6) | st.sampled_from(TOKENS)
        ),
        min_size=1,
        max_size=6,
    ),
)
def test_mutated_scenes(seed: str, edits: list[tuple[int, int, str]]) -> None:
    text = seed
    for position, deleted, inserted in edits:
        position %= len(text) + 1
        text = text[:position] + inserted + text[position + deleted :]
    check(text)
