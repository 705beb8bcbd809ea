"""Magnitudes the tracer cannot represent (issue 18, items 1 and 2).

Seeded scenes and ``.csd`` files with numbers around and beyond the limits
of docs/scene-language.md ("Magnitudes") are rendered by ``portray render``
in a subprocess: none may die by a signal; each exits 0 with a finite
image, or 1 with exactly one ``portray: error:`` line that names the file,
line and column of the number to blame (file and line for a ``.csd``), and
never a traceback.
"""

from __future__ import annotations

import random
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from portray.imageio import read_image

# docs/scene-language.md, "Magnitudes".
LIMIT = 1e30
INTENSITY_LIMIT = 3.4e38
FLOAT32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class Outcome:
    returncode: int
    stderr: str
    image: np.ndarray | None


def run_portray(arguments: list[str], cwd: Path) -> Outcome:
    """``portray ARGUMENTS`` in a subprocess, checked against the contract:
    no signal, no traceback; 0 with a finite image, or 1 with one line."""
    process = subprocess.run(
        [sys.executable, "-m", "portray", *arguments],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )
    what = f"portray {' '.join(arguments)}: {process.stderr!r}"
    assert process.returncode >= 0, f"killed by signal {-process.returncode}: {what}"
    assert "Traceback" not in process.stderr, what
    assert "internal error" not in process.stderr, what
    image = None
    if process.returncode == 0:
        assert "error" not in process.stderr, what
        if arguments[0] in ("render", "convert"):
            output = cwd / arguments[arguments.index("-o") + 1 if "-o" in arguments else 2]
            image, _ = read_image(output)
            assert np.isfinite(image).all(), what
    else:
        assert process.returncode == 1, what
        lines = process.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("portray: error: "), what
    return Outcome(process.returncode, process.stderr, image)


def render(scene: str, cwd: Path, output: str = "out.exr", *options: str) -> Outcome:
    return run_portray(
        ["render", scene, "-o", output, "--size", "16x12", "--no-aa", "-q", *options], cwd
    )


def run_all(jobs: list[tuple[str, Path]]) -> list[Outcome]:
    """Renders of several scenes, two at a time (each into its own image)."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(lambda job: render(job[0], job[1], f"{Path(job[0]).stem}.exr"), jobs))


def error_location(outcome: Outcome, file: str) -> tuple[int, int]:
    match = re.match(rf"portray: error: {re.escape(file)}:(\d+):(\d+): ", outcome.stderr)
    assert match, outcome.stderr
    return int(match.group(1)), int(match.group(2))


# A scene with one number left open: each slot is (line, text before the
# number, text after it, kind). The class leaves reach 250 times the
# instance's scale from its origin (block at 200 of size 50).
BASE = [
    "camera at ({}, 0, 5000)",
    "target at (0, {}, 0)",
    "light point intensity {} white at (1000, 2000, 3000)",
    "light spot(2, 30) intensity 1e7 white at (-1000, 2000, 3000) toward ({}, 0, 0)",
    "class pair is sphere at (0, 0, 0) scale (100, 100, 100) + "
    "block at (200, 0, 0) scale (50, 50, 50)",
    "object is shiny red pair at (0, 0, 0) scale ({0}, {0}, {0})",
    "object is dull white cone at ({}, -500, 0) scale (300, 300, 300)",
    "ambient intensity {} white",
]
DEFAULTS = ["0", "0", "1e7", "0", "", "2", "0", "0.3"]
KINDS = ["coordinate", "coordinate", "intensity", "coordinate", "", "scale", "coordinate", "i"]


def scene_with(slot: int, number: str) -> str:
    lines = [
        template.format(number if index == slot else DEFAULTS[index])
        for index, template in enumerate(BASE)
    ]
    return "\n".join(lines) + "\n"


def expected_error(slot: int, value: float) -> tuple[int, int] | None:
    """Where the compiler must refuse ``value`` in ``slot`` (line, column),
    or ``None`` if it must accept it."""
    template = BASE[slot]
    number_column = template.index("{") + 1
    kind = KINDS[slot]
    if kind in ("intensity", "i"):
        return (slot + 1, number_column) if abs(value) > INTENSITY_LIMIT else None
    if abs(value) > LIMIT:
        return (slot + 1, number_column)
    if kind == "scale" and (250 * value > LIMIT or 50 * value < 1 / LIMIT):
        # The placement of the class's leaves: reported at the scale.
        return (slot + 1, template.index("scale (") + len("scale ") + 1)
    return None


def hostile_value(generator: random.Random, slot: int) -> float:
    """A value around or beyond the limits for ``slot``, not within 1% of
    a threshold (where rounding would make the expectation fragile)."""
    kind = KINDS[slot]
    thresholds = {
        "intensity": [INTENSITY_LIMIT],
        "i": [INTENSITY_LIMIT],
        "scale": [LIMIT, LIMIT / 250, 1 / (50 * LIMIT)],
    }.get(kind, [LIMIT])
    while True:
        if kind == "scale":
            # Beyond the limit itself, within it but placing the class's
            # leaves beyond it (stretched, shrunk), or fine.
            low, high = generator.choice([(30, 35), (27.4, 30), (-35, -31.7), (-25, 25)])
            value = 10 ** generator.uniform(low, high)
        elif kind in ("intensity", "i"):
            value = 10 ** generator.uniform(30.0, 45.0)
        else:
            value = generator.choice([-1, 1]) * 10 ** generator.uniform(25.0, 35.0)
        if all(abs(abs(value) / threshold - 1) > 0.01 for threshold in thresholds):
            return value


def test_seeded_numbers_beyond_the_limits_are_refused_at_the_number(tmp_path: Path) -> None:
    generator = random.Random(18_001)
    slots = [index for index, kind in enumerate(KINDS) if kind]
    cases = []
    for case in range(32):
        slot = slots[case % len(slots)]
        value = hostile_value(generator, slot)
        if KINDS[slot] == "scale" or value > 0:
            text = f"{value:.6e}"
        else:
            text = f"- {abs(value):.6e}" if case % 2 else f"{value:.6e}"
        cases.append((slot, float(text.replace(" ", "")), text))
    jobs = []
    for index, (slot, _, text) in enumerate(cases):
        (tmp_path / f"case{index}.scn").write_text(scene_with(slot, text))
        jobs.append((f"case{index}.scn", tmp_path))
    refused = 0
    for index, ((slot, value, text), outcome) in enumerate(zip(cases, run_all(jobs), strict=True)):
        expected = expected_error(slot, value)
        what = f"case {index}: {BASE[slot]!r} with {text}: {outcome.stderr}"
        if expected is None:
            assert outcome.returncode == 0, what
        else:
            assert outcome.returncode == 1, what
            assert error_location(outcome, f"case{index}.scn") == expected, what
            assert "beyond the" in outcome.stderr, what
            refused += 1
    assert 8 < refused < 32


def test_the_issue_scenes_are_refused_not_killed(tmp_path: Path) -> None:
    # Issue 18: blocks whose box areas overflow (the build recursed until
    # SIGSEGV), and a light of 1e39 (+Inf pixels, exit 0).
    blocks = "".join(
        f"object is block at ({index}e150, 0, -1e6) scale (1e154, 1e154, 1)\n"
        for index in range(10)
    )
    (tmp_path / "far.scn").write_text(blocks)
    (tmp_path / "bright.scn").write_text(
        "light point intensity 1e39 white at (0, 0, 3000)\n"
        "object is sphere at (0, 0, 0) scale (1000, 1000, 1000)\n"
    )
    far, bright = run_all([("far.scn", tmp_path), ("bright.scn", tmp_path)])
    assert error_location(far, "far.scn") == (1, 44)
    assert error_location(bright, "bright.scn") == (1, 23)


def enlarged(csd: str, pad: float) -> str:
    """``csd`` with every bound of every non-empty box moved out by ``pad``."""
    lines = []
    for line in csd.splitlines():
        fields = line.split()
        if fields and fields[0] in ("P", "+", "&", "-", "O"):
            box = [float(value) for value in fields[-6:]]
            if all(box[axis] <= box[axis + 3] for axis in range(3)):
                moved = [v - pad for v in box[:3]] + [v + pad for v in box[3:]]
                fields[-6:] = [repr(v) for v in moved]
        lines.append(" ".join(fields))
    return "\n".join(lines) + "\n"


def test_csd_with_enlarged_boxes_keeps_its_picture_or_is_refused(tmp_path: Path) -> None:
    # Twelve objects, so that rays walk the hierarchy over the boxes.
    text = scene_with(-1, "") + "".join(
        f"object is light blue sphere at ({x}, {y}, -200) scale (60, 60, 60)\n"
        for x in (-600, -200, 200, 600)
        for y in (-300, 300)
    )
    (tmp_path / "base.scn").write_text(text)
    base = run_portray(["compile", "base.scn", "-o", "base.csd", "-q"], tmp_path)
    assert base.returncode == 0
    csd = (tmp_path / "base.csd").read_text()
    first_box_line = 1 + next(
        index for index, line in enumerate(csd.splitlines()) if line.startswith("P ")
    )
    generator = random.Random(18_002)
    pads = [10 ** generator.uniform(0.0, 29.0) for _ in range(8)]
    pads += [10 ** generator.uniform(30.5, 300.0) for _ in range(6)] + [1.7e308]
    jobs = [("base.csd", tmp_path)]
    for index, pad in enumerate(pads):
        (tmp_path / f"big{index}.csd").write_text(enlarged(csd, pad))
        jobs.append((f"big{index}.csd", tmp_path))
    original, *outcomes = run_all(jobs)
    assert original.returncode == 0 and original.image is not None
    for index, (pad, outcome) in enumerate(zip(pads, outcomes, strict=True)):
        what = f"boxes enlarged by {pad:e}: {outcome.stderr}"
        if pad < LIMIT:
            assert outcome.returncode == 0, what
            assert outcome.image is not None
            assert outcome.image.tobytes() == original.image.tobytes(), what
        else:
            assert outcome.returncode == 1, what
            assert outcome.stderr.startswith(f"portray: error: big{index}.csd:{first_box_line}: ")
            assert "beyond the 1e30" in outcome.stderr, what


def test_a_csg_tree_deeper_than_the_compiler_allows_is_refused(tmp_path: Path) -> None:
    (tmp_path / "one.scn").write_text("object is sphere at (0, 0, 0) scale (100, 100, 100)\n")
    assert run_portray(["compile", "one.scn", "-o", "one.csd", "-q"], tmp_path).returncode == 0
    lines = (tmp_path / "one.csd").read_text().splitlines()
    primitive = next(line for line in lines if line.startswith("P "))
    head = [line for line in lines if line[0] not in "PO+&-S"]
    body = [primitive]
    for _ in range(300):
        body += [primitive, "+ -100 -100 -100 100 100 100"]
    (tmp_path / "deep.csd").write_text("\n".join([*head, *body, "O -100 -100 -100 100 100 100"]))
    outcome = render("deep.csd", tmp_path)
    # The 256th operator is the 257th level: its line.
    line = len(head) + 1 + 2 * 256
    assert outcome.stderr.startswith(f"portray: error: deep.csd:{line}: "), outcome.stderr
    assert "256" in outcome.stderr


@pytest.mark.parametrize(
    "output, options",
    [("near.exr", ()), ("near_srgb.exr", ("--display", "srgb")), ("near.png", ())],
)
def test_a_light_at_the_limit_near_a_surface_saturates_and_says_so(
    tmp_path: Path, output: str, options: tuple[str, ...]
) -> None:
    (tmp_path / "near.scn").write_text(
        "camera at (0, 0, 50) ambient intensity 3.4e38 white\n"
        "light point intensity 3.4e38 white at (0, 0, 10.5)\n"
        "object is dullest white sphere at (0, 0, 0) scale (10, 10, 10)\n"
    )
    outcome = render("near.scn", tmp_path, output, *options)
    assert outcome.returncode == 0 and outcome.image is not None
    assert "portray: warning:" in outcome.stderr and "saturated" in outcome.stderr
    if output == "near.exr":
        assert outcome.image.max() == np.float32(FLOAT32_MAX)
        # portray's own convert reads it back (it refused the +Inf file).
        again = run_portray(["convert", output, "again.png", "-q"], tmp_path)
        assert again.returncode == 0
