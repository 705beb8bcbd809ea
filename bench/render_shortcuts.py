"""What each of the tracer's shortcuts saves: every scene rendered with all
of them and with one turned off (`RenderSettings.without`, `portray render
--without`), alternating, on a scene built or chosen to exercise it; the
speed-up (median against median) and the image difference.

A shortcut turned off does the work it leaves out and throws away what it
cannot use, so an exact shortcut must give the same image bit for bit; the
two adaptive ones (faint lights, adaptive depth) may change a pixel by up
to their threshold, and supersampling only at edges by whatever an edge
smaller than a pixel's corners hides.

Usage: python bench/render_shortcuts.py [--runs 5] [--size 512]
"""

from __future__ import annotations

import argparse
import os
import statistics
import warnings
from pathlib import Path

import numpy as np
from machine import describe_machine  # bench/ is on sys.path when run as a script
from scaling_spheres import sphere_scene
from time_vs_error import many_lights

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
SCENES = Path(__file__).parents[1] / "scenes"

# Each shortcut, the scene that exercises it, and what it may change.
CASES = [
    ("hierarchy", "mirrors-1000", "exact"),
    ("camera-buffer", "spheres-1000", "exact"),
    ("light-buffer", "spheres-1000", "exact"),
    ("shadow-cache", "32-lights", "exact"),
    ("light-buffer", "32-lights", "exact"),
    ("light-buffer", "spotlit", "exact"),
    ("convex-exit", "32-lights", "exact"),
    ("lights-behind", "32-lights", "exact"),
    ("spot-cones", "spotlit", "exact"),
    ("fill-lights", "spotlit", "exact"),
    ("faint-lights", "32-lights", "adaptive threshold 1/512"),
    ("faint-lights", "glass8", "adaptive threshold 1/512"),
    ("adaptive-depth", "glass8", "adaptive threshold 1/512"),
    ("edges-only", "glass8", "edges inside a pixel"),
    ("shared-edges", "glass8", "exact"),
]


def scene_text(name: str) -> tuple[str, str]:
    if name == "spheres-1000":
        return sphere_scene(1000), "."
    if name == "mirrors-1000":
        # Mirrors: their reflected rays, which no buffer answers, walk the hierarchy.
        return sphere_scene(1000).replace("dull smooth", "shiny smoothest"), "."
    if name == "32-lights":
        return many_lights(), "."
    return (SCENES / f"{name}.scn").read_text(), str(SCENES)


def main() -> None:
    import colour

    from portray import _core
    from portray.rendering import RenderSettings, render_compiled

    warnings.filterwarnings("ignore", module="colour")
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--runs", type=int, default=5)
    options.add_argument("--size", type=int, default=512)
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    size = arguments.size
    # Without the hierarchy every reflected ray tests all 1000 spheres: a smaller picture.
    sizes = {"mirrors-1000": size // 2}
    print(
        f"{size}x{size} ({size // 2}x{size // 2} for mirrors-1000), default settings, "
        f"{arguments.runs} alternating runs each, medians"
    )
    for shortcut, scene, may_change in CASES:
        text, folder = scene_text(scene)
        compiled = _core.compile_text(text, f"{scene}.scn", folder)
        side = sizes.get(scene, size)
        settings = {
            "with": RenderSettings(width=side, height=side),
            "without": RenderSettings(width=side, height=side, without=(shortcut,)),
        }
        render_compiled(compiled, settings["with"])  # builds the scene's world once
        times: dict[str, list[float]] = {"with": [], "without": []}
        results = {}
        for _ in range(arguments.runs):
            for key, setting in settings.items():
                results[key] = render_compiled(compiled, setting)
                times[key].append(results[key].seconds)
        fast, slow = statistics.median(times["with"]), statistics.median(times["without"])
        taken, left = results["with"], results["without"]
        white = taken.white
        lab = [colour.XYZ_to_Lab(r.xyz / white[1], colour.XYZ_to_xy(white)) for r in (taken, left)]
        delta = colour.delta_E(lab[0], lab[1], method="CIE 2000")
        identical = np.array_equal(taken.xyz, left.xyz)
        largest_y = float(np.abs(taken.xyz[..., 1] - left.xyz[..., 1]).max() / white[1])
        difference = (
            "identical"
            if identical
            else f"ΔE00 mean {delta.mean():.2e} max {delta.max():.2e}, |ΔY| max {largest_y:.2e}"
        )
        rays = sum(v for k, v in left.counters.items() if k.endswith("_rays")) - sum(
            v for k, v in taken.counters.items() if k.endswith("_rays")
        )
        tests = left.counters["objects_tested"] - taken.counters["objects_tested"]
        if shortcut == "convex-exit":
            # The primitive a shadow ray leaves is handed on by the traversal
            # and then not tested: the counter of those says what it saves.
            tests = taken.counters["convex_skipped"]
        print(
            f"  {shortcut:>14} on {scene:<12} {fast * 1000:7.1f} ms with, {slow * 1000:7.1f} ms "
            f"without: saves {1 - fast / slow:4.0%} ({slow / fast:.2f}x); rays saved {rays:,}, "
            f"object tests saved {tests:,}; image {difference} (may change: {may_change})"
        )


if __name__ == "__main__":
    main()
