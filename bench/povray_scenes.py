"""portray against POV-Ray 3.7 on five scenes (glass8, everything, spotlit,
a CSG-heavy one and one with 32 lights), each written for POV-Ray by
bench/pov_scene.py, alternating runs at the same resolution with
comparable adaptive anti-aliasing (POV-Ray +AM1 +A0.1 +R3; portray's
default 3 x 3 refinement) and depth (10, bailout 1/512). Prints the ratio
of medians of render time (POV-Ray's "Trace Time", portray's own timer)
and of whole-process wall time, and writes the two renderers' pictures side
by side.

Usage: python bench/povray_scenes.py [--runs 5] [--size 512]
       [--sheet bench/figures/povray-scenes.png]
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import bench_arguments, write_sheet  # bench/ is on sys.path when run as a script
from pov_scene import pov_text
from time_vs_error import csg_heavy, many_lights

HERE = Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"


def run_portray(scene: Path, size: int, output: Path) -> tuple[float, float]:
    started = time.perf_counter()
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "portray",
            "render",
            str(scene),
            "-o",
            str(output),
            "--size",
            f"{size}x{size}",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    wall = time.perf_counter() - started
    render = float(re.search(r"\): ([0-9.]+) s,", result.stdout).group(1))  # type: ignore[union-attr]
    return render, wall


# Adaptive anti-aliasing comparable with portray's default 3 x 3 refinement.
COMPARABLE_AA = ("+AM1", "+A0.1", "+R3")


def run_povray(
    scene: Path, size: int, output: Path, flags: tuple[str, ...] = COMPARABLE_AA
) -> tuple[float, float]:
    """POV-Ray's trace time and the whole process's wall time."""
    started = time.perf_counter()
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
    wall = time.perf_counter() - started
    trace = re.search(r"Trace Time:.*\(([0-9.]+) seconds\)", result.stderr)
    return float(trace.group(1)), wall  # type: ignore[union-attr]


def main() -> None:
    from portray.compiler import compiled_scene
    from portray.imageio import read_image

    arguments = bench_arguments(
        __doc__, needs_povray=True, runs=5, size=512, sheet=str(HERE / "figures/povray-scenes.png")
    )
    size = arguments.size
    rows = []
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        scenes = {
            "glass8": SCENES / "glass8.scn",
            "everything": SCENES / "everything.scn",
            "spotlit": SCENES / "spotlit.scn",
        }
        for label, text in (("csg-heavy", csg_heavy()), ("32-lights", many_lights())):
            path = folder / f"{label}.scn"
            path.write_text(text)
            scenes[label] = path
        print(
            f"{size}x{size}, {arguments.runs} alternating runs each, medians "
            "(render time; whole process):"
        )
        for label, scene in scenes.items():
            pov = folder / f"{label}.pov"
            pov.write_text(pov_text(compiled_scene(scene).to_dict(), size, size))
            mine_png, theirs_png = folder / f"{label}-portray.png", folder / f"{label}-pov.png"
            run_portray(scene, size, mine_png)  # compile the .csd, warm the caches
            run_povray(pov, size, theirs_png)
            mine, theirs = [], []
            for _ in range(arguments.runs):
                mine.append(run_portray(scene, size, mine_png))
                theirs.append(run_povray(pov, size, theirs_png))
            ratios = []
            for k in (0, 1):
                a = statistics.median(run[k] for run in mine)
                b = statistics.median(run[k] for run in theirs)
                ratios.append((a, b, a / b))
            (ra, rb, rr), (wa, wb, wr) = ratios
            print(
                f"  {label:>10}: render portray {ra:.3f} s, POV-Ray {rb:.3f} s, ratio {rr:.3f}; "
                f"whole process {wa:.3f} s vs {wb:.3f} s, ratio {wr:.3f}"
            )
            pictures = [read_image(p)[0][..., :3] for p in (mine_png, theirs_png)]
            rows.append(np.concatenate(pictures, axis=1)[::2, ::2])
    write_sheet(arguments.sheet, rows, 0, "portray left, POV-Ray right")


if __name__ == "__main__":
    main()
