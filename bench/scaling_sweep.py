"""Time per ray against the number of primitives (10 to 100,000 spheres,
equal projected coverage, as bench/scaling_spheres.py) and against the
resolution (glass8 from 128 x 128 to 2048 x 2048), plotted on log axes.

Usage: python bench/scaling_sweep.py [--runs 3] [--plot bench/figures/scaling.png]
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

from common import bench_arguments, finish_axes, save_figure  # bench/ is on sys.path
from scaling_spheres import sphere_scene

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

COUNTS = (10, 30, 100, 300, 1_000, 3_000, 10_000, 30_000, 100_000)
SIZES = (128, 256, 512, 1024, 2048)


def main() -> None:
    from portray.compiler import compiled_scene
    from portray.rendering import RenderSettings, render_compiled

    arguments = bench_arguments(
        __doc__, runs=3, plot=str(Path(__file__).parent / "figures/scaling.png")
    )

    def measure(path: Path, settings: RenderSettings) -> tuple[float, int]:
        times, rays = [], 0
        for _ in range(arguments.runs):
            # A fresh scene each run: the time includes building its world.
            result = render_compiled(compiled_scene(path), settings)
            times.append(result.seconds)
            rays = sum(v for k, v in result.counters.items() if k.endswith("_rays"))
        return statistics.median(times), rays

    by_count: dict[str, list[tuple[int, float, float]]] = {
        "default": [],
        "no-aa": [],
        "no-aa, tracing only": [],
    }
    with tempfile.TemporaryDirectory() as folder:
        print(f"spheres, 512x512, median of {arguments.runs} (ns per ray; whole render):")
        for count in COUNTS:
            path = Path(folder) / f"spheres{count}.scn"
            path.write_text(sphere_scene(count))
            compiled_scene(path)  # the .csd, compiled once
            for label, settings in (
                ("default", RenderSettings()),
                ("no-aa", RenderSettings(aa_threshold=None)),
            ):
                seconds, rays = measure(path, settings)
                by_count[label].append((count, seconds, seconds / rays * 1e9))
            # The set-up (world and hierarchy built, serial) alone: a 1 x 1 render.
            setup, _ = measure(path, RenderSettings(width=1, height=1, aa_threshold=None))
            (_, a, pa), (_, b, pb) = by_count["default"][-1], by_count["no-aa"][-1]
            rays = b / pb * 1e9
            by_count["no-aa, tracing only"].append((count, b - setup, (b - setup) / rays * 1e9))
            print(
                f"  {count:>7,}: default {pa:6.0f} ns/ray {a:7.3f} s; "
                f"no anti-aliasing {pb:6.0f} ns/ray {b:7.3f} s, of which set-up "
                f"{setup * 1e3:.1f} ms ({(b - setup) / rays * 1e9:.0f} ns/ray tracing)"
            )
    by_size: list[tuple[int, float, float]] = []
    glass8 = Path(__file__).parents[1] / "scenes/glass8.scn"
    print(f"glass8 by resolution, default settings, median of {arguments.runs}:")
    for size in SIZES:
        seconds, rays = measure(glass8, RenderSettings(width=size, height=size))
        by_size.append((size, seconds, seconds / rays * 1e9))
        print(f"  {size:>5}x{size:<5}: {seconds / rays * 1e9:6.0f} ns/ray {seconds:7.3f} s")
    plot(Path(arguments.plot), by_count, by_size)
    print(f"plot: {arguments.plot}")


def plot(
    path: Path,
    by_count: dict[str, list[tuple[int, float, float]]],
    by_size: list[tuple[int, float, float]],
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for label, rows in by_count.items():
        left.loglog([r[0] for r in rows], [r[2] for r in rows], "o-", label=label)
    counts = [r[0] for r in by_count["no-aa"]]
    first = by_count["no-aa"][0][2]
    import math

    left.loglog(
        counts,
        [first * math.log(c) / math.log(counts[0]) for c in counts],
        "k:",
        label="∝ log n (from 10)",
    )
    finish_axes(
        left,
        "Cost per ray against scene size, 512 x 512",
        "spheres (equal projected coverage)",
        "ns per ray (all kinds)",
    )
    right.loglog([r[0] ** 2 for r in by_size], [r[2] for r in by_size], "o-", label="ns per ray")
    right.loglog([r[0] ** 2 for r in by_size], [r[1] * 1e3 for r in by_size], "s-", label="ms")
    finish_axes(right, "glass8 against resolution (default settings)", "pixels")
    save_figure(figure, path)


if __name__ == "__main__":
    main()
