"""POV-Ray 3.7's settings for the distributed effects of a portray scene,
written by bench/pov_scene.py (focal_blur for a lens, area lights for
sized lights, micro-normals under a mirror for glossy surfaces): the levels
that trade time for error, and the converged picture's.

The knob is the one that samples the scene's effect. With a lens, focal
blur's `blur_samples` (they jitter over the pixel and the lens, so they
also average sized lights' jitter and the micro-normals; anti-aliasing off),
with the area lights' grids growing alongside. With sized lights and no
lens, the area lights' grids (`adaptive`, `jitter`) under POV-Ray's adaptive
anti-aliasing as bench/povray_scenes.py sets it. With glossy surfaces
alone, anti-aliasing (+AM2, every pixel refined, +R the depth): only
supersampling averages the micro-normals. The reference takes each knob past
the last level, with focal blur's adaptive stop made strict (with a lens and
sized lights together, 256 lens rays and every point of 9 x 9 grids: what a
shared two-core machine allowed).
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pov_scene import pov_text  # bench/ is on sys.path when run as a script
from povray_scenes import COMPARABLE_AA


@dataclass(frozen=True)
class Level:
    """One POV-Ray setting: its label, bench/pov_scene.py's sampling
    arguments, command-line flags and whether focal blur's adaptive stop is
    made strict (``confidence 0.9999 variance 1e-7``: every sample taken)."""

    label: str
    blur_samples: int
    area: int
    adaptive: int
    flags: tuple[str, ...]
    strict: bool = False


def _effects(scene: dict[str, Any]) -> tuple[bool, bool]:
    lens = scene["camera"].get("lens") is not None
    sized = any(light["kind"] in ("sphere", "rectangle") for light in scene["lights"])
    return lens, sized


def levels(scene: dict[str, Any]) -> list[Level]:
    """The settings that trade time for error on ``scene``
    (``CompiledScene.to_dict()``).

    Examples
    --------
    >>> scene = {"camera": {"lens": None}, "lights": [{"kind": "point"}]}
    >>> [level.label for level in levels(scene)][:2]
    ['+AM2 +A0 +R1', '+AM2 +A0 +R2']
    """
    lens, sized = _effects(scene)
    if lens:
        grids = (3, 3, 5, 5, 9, 9)
        return [
            Level(f"blur_samples {b}, area {n}", b, n, 1, ("-A",))
            for b, n in zip((4, 8, 16, 32, 64, 128), grids, strict=True)
        ]
    if sized:
        return [
            Level(f"area {n} adaptive {a}", 0, n, a, COMPARABLE_AA)
            for n, a in ((3, 0), (5, 1), (9, 1), (9, 2), (17, 2), (17, 3))
        ]
    return [
        Level(f"+AM2 +A0 +R{depth}", 0, 0, 0, ("+AM2", "+A0.0", f"+R{depth}"))
        for depth in (1, 2, 3, 4)
    ]


def reference(scene: dict[str, Any]) -> Level:
    """The converged picture's setting for ``scene``."""
    lens, sized = _effects(scene)
    if lens:
        # 1,024 lens rays over every point of a 17 x 17 grid took over 6
        # minutes at 128 x 128 with two sized lights: fewer of each there.
        return Level("reference", 256 if sized else 1024, 9 if sized else 17, 3, ("-A",), True)
    if sized:
        return Level("reference", 0, 17, 4, ("+AM1", "+A0.0", "+R3"))
    return Level("reference", 0, 0, 0, ("+AM2", "+A0.0", "+R5"))


def pov_variant(scene: dict[str, Any], width: int, height: int, level: Level) -> str:
    """POV-Ray 3.7 text of ``scene`` sampled as ``level`` says."""
    text = pov_text(
        scene,
        width,
        height,
        blur_samples=max(level.blur_samples, 1),
        area=max(level.area, 2),
        adaptive=level.adaptive,
    )
    if level.strict:
        line = f"  blur_samples {level.blur_samples}\n"
        text = text.replace(line, line + "  confidence 0.9999\n  variance 1e-7\n", 1)
    return text


def trace_seconds(stderr: str) -> tuple[float, float]:
    r"""POV-Ray 3.7's trace time from its statistics: wall seconds and the
    CPU seconds of all its threads.

    Examples
    --------
    >>> trace_seconds(
    ...     "  Trace Time:       0 hours  0 minutes  0 seconds (0.013 seconds)\n"
    ...     "              using 2 thread(s) with 0.025 CPU-seconds total"
    ... )
    (0.013, 0.025)
    """
    found = re.search(
        r"Trace Time:.*\(([0-9.]+) seconds\)\s*using \d+ thread\(s\) with ([0-9.]+) CPU-seconds",
        stderr,
    )
    if found is None:
        raise ValueError("POV-Ray printed no trace time")
    return float(found.group(1)), float(found.group(2))


def run_povray_timed(
    scene: Path, size: int, output: Path, flags: tuple[str, ...]
) -> tuple[float, float]:
    """Renders ``scene`` (``size`` pixels square) to ``output`` with
    ``flags``, as bench/povray_scenes.py's ``run_povray`` does; its trace
    time, wall and CPU seconds."""
    result = subprocess.run(
        [
            "povray",
            f"+I{scene}",
            f"+O{output}",
            "+FN",
            f"+W{size}",
            f"+H{size}",
            "-D",
            "-V",
            *flags,
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return trace_seconds(result.stderr)
