"""Cost against the number of objects: 10,000 small spheres against 10, at
the same resolution and settings, median of alternating runs.

With --backdrop, the same spheres stand before a wall (every pixel sees a
surface, and the spheres' shadows fall on it): a second view of the cost
of many objects, where shading is part of every pixel.

Usage: python bench/scaling_spheres.py [--runs 3] [--size 512] [--backdrop]
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import tempfile
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script

# As `portray render` does: OpenBLAS's spinning threads would take a core
# from the render (colour-science loads scipy when the spectra are made).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def sphere_scene(count: int, seed: int = 7, backdrop: bool = False) -> str:
    """`count` spheres in a 2000-unit cube, their radius shrinking as
    1/sqrt(count) so that their total projected area, and so the share of
    the picture they cover (before overlaps), is the same whatever the
    count: 10 spheres of radius 278.5, 10,000 of radius 8.8."""
    rng = random.Random(seed)
    radius = 600 / 10 ** (1 / 3) * (10 / count) ** 0.5
    lines = [
        "camera at (0, 0, 6000)",
        "ambient intensity 0.2 white",
        "background dark grayish blue",
        "light beam intensity 0.9 white at (1, 2, 3) toward (0, 0, 0)",
    ]
    if backdrop:
        lines.append("object is dull light gray block at (0, 0, -1500) scale (4000, 4000, 10)")
    for _ in range(count):
        x, y, z = (rng.uniform(-1000, 1000) for _ in range(3))
        lines.append(
            f"object is dull smooth light moderate red sphere at ({x:.2f}, {y:.2f}, {z:.2f}) "
            f"scale ({radius:.3f}, {radius:.3f}, {radius:.3f})"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    import portray
    from portray.compiler import compiled_scene
    from portray.rendering import RenderSettings

    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--runs", type=int, default=3)
    options.add_argument("--size", type=int, default=512)
    options.add_argument("--backdrop", action="store_true")
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    variants = {
        "default settings": RenderSettings(width=arguments.size, height=arguments.size),
        "no anti-aliasing": RenderSettings(
            width=arguments.size, height=arguments.size, aa_threshold=None
        ),
    }
    with tempfile.TemporaryDirectory() as name:
        paths = {}
        for count in (10, 10_000):
            paths[count] = Path(name) / f"spheres{count}.scn"
            paths[count].write_text(sphere_scene(count, backdrop=arguments.backdrop))
            compiled_scene(paths[count])  # the .csd, compiled once
        for label, settings in variants.items():
            times: dict[int, list[float]] = {10: [], 10_000: []}
            rays: dict[int, int] = {}
            for _ in range(arguments.runs):
                for count, path in paths.items():
                    # A fresh scene each run, as `portray render` has: the
                    # render time includes building its world (the BVH),
                    # which a scene keeps after its first render.
                    compiled = compiled_scene(path)
                    result = portray.rendering.render_compiled(compiled, settings)
                    times[count].append(result.seconds)
                    rays[count] = sum(v for k, v in result.counters.items() if k.endswith("_rays"))
            few, many = statistics.median(times[10]), statistics.median(times[10_000])
            per_few, per_many = few / rays[10], many / rays[10_000]
            scene = ", spheres before a wall" if arguments.backdrop else ""
            print(f"{arguments.size}x{arguments.size}{scene}, {label}, median of {arguments.runs}:")
            print(f"  10 spheres:     {few:.3f} s ({rays[10]} rays, {per_few * 1e9:.0f} ns/ray)")
            print(
                f"  10,000 spheres: {many:.3f} s ({rays[10_000]} rays, {per_many * 1e9:.0f} ns/ray)"
            )
            print(f"  10,000 / 10 = {many / few:.2f}x time, {per_many / per_few:.2f}x per ray")


if __name__ == "__main__":
    main()
