"""What the render plan saves: the one whole-scene decision (one spectral
band for a scene whose spectra are all flat) timed against rendering
without it, alternating, with the image difference; and, for the shipped
scenes, the work the core's own skips left out (counted as it renders).

Usage: python bench/render_plan.py [--runs 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import warnings
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# The grey scene of the plan's test: every colour grey.
GREY = (Path(__file__).parents[1] / "tests/portray/grey.scn").read_text()


def main() -> None:
    import colour

    from portray import _core
    from portray.compiler import compiled_scene
    from portray.rendering import RenderSettings, render_compiled

    warnings.filterwarnings("ignore", module="colour")
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--runs", type=int, default=7)
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    compiled = _core.compile_text(GREY, "grey.scn", ".")
    times: dict[bool, list[float]] = {True: [], False: []}
    results = {}
    for _ in range(arguments.runs):
        for plan in (True, False):
            results[plan] = render_compiled(compiled, RenderSettings(plan=plan))
            times[plan].append(results[plan].seconds)
    lab = [
        colour.XYZ_to_Lab(r.xyz / r.white[1], colour.XYZ_to_xy(r.white))
        for r in (results[True], results[False])
    ]
    delta = colour.delta_E(lab[0], lab[1], method="CIE 2000")
    planned, full = statistics.median(times[True]), statistics.median(times[False])
    print(
        f"grey scene, 512x512, median of {arguments.runs}: one band {planned:.3f} s, "
        f"6 samples {full:.3f} s, speed-up {full / planned:.2f}x; image difference ΔE00 "
        f"mean {delta.mean():.2e}, max {delta.max():.2e} (declared bound 0.01)"
    )
    scenes = Path(__file__).parents[1] / "scenes"
    print("the core's own skips, 512x512 (default settings):")
    for name in ("glass8.scn", "everything.scn", "spotlit.scn"):
        counters = render_compiled(compiled_scene(scenes / name), RenderSettings()).counters
        traced = counters["shadow_rays"]
        skipped = {
            "behind": counters["lights_behind"],
            "outside a cone": counters["lights_outside_cone"],
            "fill light": counters["fill_unshadowed"],
            "too faint": counters["shadows_culled"],
        }
        total = traced + sum(skipped.values())
        parts = ", ".join(f"{k} {v:,}" for k, v in skipped.items())
        print(
            f"  {name}: shadow rays traced {traced:,} of {total:,} light tests "
            f"({100 * (1 - traced / max(total, 1)):.0f}% skipped: {parts}); secondary rays "
            f"not traced {counters['depth_culled']:,}"
        )


if __name__ == "__main__":
    main()
