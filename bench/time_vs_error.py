"""Run time against error: for each benchmark scene, a converged reference
(400 equal 1 nm bands, 8 x 8 samples per pixel on a regular grid, depth
limit 10 with no adaptive depth cut), then renders that trade time for
error (spectral layout, anti-aliasing threshold and depth, adaptive-depth
threshold, depth limit), each timed (median of runs) and compared with the
reference: mean and 95th-percentile CIEDE2000 over pixels (Lab relative to
the scene white) and mean FLIP (flip-evaluator) on the sRGB pictures.
Plots time against mean ΔE00 per scene, Pareto front marked, default
starred.

Usage: python bench/time_vs_error.py [--size 256] [--runs 3] [--crop N] [--reference-bands 400]
       [--plot bench/figures/time-vs-error.png] [--scenes glass8,everything,...]
With --crop N (film-recorder sizes: --size 4096 --crop 512), each render is
timed over the whole frame and its error measured on the central N x N
pixels, the only part the reference renders (a glass-filled crop at full
depth is slow: --reference-bands 81 keeps it to minutes).
Scenes: glass8, everything, spotlit, csg-heavy, 32-lights (the default set),
spheres-10k, spheres-100k (bench/scaling_spheres.py's scenes).
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
from common import save_figure  # bench/ is on sys.path when run as a script
from machine import describe_machine
from scaling_spheres import sphere_scene

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
SCENES = Path(__file__).parents[1] / "scenes"


def csg_heavy(seed: int = 3) -> str:
    """Twelve objects, each a tree of four to six primitives under every
    operator, nested three deep."""
    rng = random.Random(seed)
    lines = [
        "camera at (0, 400, 1600)",
        "target at (0, 60, 0)",
        "light point intensity 2e6 white at (600, 1200, 900)",
        "light point intensity 8e5 light blue at (-900, 700, 600)",
        "object is roughest medium gray block at (0, -10, 0) scale (1200, 10, 1200)",
    ]
    colours = ["moderate red", "light yellow", "dark green", "blue", "light purple", "orange"]
    for index in range(12):
        x, z = (index % 4 - 1.5) * 260, (index // 4 - 1) * 260
        c = "shiny smooth " + rng.choice(colours)
        lines.append(
            f"object is (({c} block at ({x}, 80, {z}) scale (80, 80, 80) - "
            f"{c} sphere at ({x + 40}, 120, {z + 40}) scale (70, 70, 70)) & "
            f"({c} sphere at ({x}, 80, {z}) scale (105, 105, 105) + {c} cylinder at "
            f"({x - 100}, 80, {z}) scale (200, 30, 30))) - ({c} cylinder at ({x}, 0, {z}) "
            f"scale (200, 25, 25) rotate (0, 0, 90) + {c} cone at ({x}, 170, {z}) "
            "scale (60, 40, 40) rotate (0, 0, -90))"
        )
    return "\n".join(lines) + "\n"


def many_lights(count: int = 32, seed: int = 5) -> str:
    """Spheres and a floor under 32 coloured point lights."""
    rng = random.Random(seed)
    lines = [
        "camera at (0, 500, 1500)",
        "target at (0, 50, 0)",
        "ambient intensity 0.05 white",
        "object is dull medium gray block at (0, -10, 0) scale (1500, 10, 1500)",
    ]
    hues = ["light red", "light orange", "light yellow", "light green", "light blue", "white"]
    for _ in range(count):
        x, y, z = rng.uniform(-900, 900), rng.uniform(200, 900), rng.uniform(-900, 900)
        lines.append(f"light point intensity 6e4 {rng.choice(hues)} at ({x:.1f}, {y:.1f}, {z:.1f})")
    for index in range(9):
        x, z = (index % 3 - 1) * 350, (index // 3 - 1) * 350
        lines.append(
            f"object is shiny smooth white sphere at ({x}, 100, {z}) scale (100, 100, 100)"
        )
    return "\n".join(lines) + "\n"


def variants(default: object) -> dict[str, object]:
    """The settings swept, one at a time around the default."""
    from portray.spectral import BandLayout, SampleLayout

    settings = default
    return {
        "default": settings,
        "bands: report's 8": replace(settings, bands=BandLayout.equal(8)),
        "bands: 4 equal": replace(settings, bands=BandLayout.equal(4)),
        "bands: 16 equal": replace(settings, bands=BandLayout.equal(16)),
        "samples: 4": replace(settings, bands=SampleLayout.optimised(4)),
        "samples: 8": replace(settings, bands=SampleLayout.optimised(8)),
        "aa: off": replace(settings, aa_threshold=None),
        "aa: threshold 0.08": replace(settings, aa_threshold=0.08),
        "aa: threshold 0.02": replace(settings, aa_threshold=0.02),
        "aa: threshold 0.01": replace(settings, aa_threshold=0.01),
        "aa: depth 2": replace(settings, aa_depth=2),
        "aa: depth 3, threshold 0.01": replace(settings, aa_depth=3, aa_threshold=0.01),
        "depth threshold 0": replace(settings, depth_threshold=0.0),
        "depth threshold 1/128": replace(settings, depth_threshold=1 / 128),
        "depth threshold 1/32": replace(settings, depth_threshold=1 / 32),
        "depth limit 2": replace(settings, max_depth=2),
        "depth limit 4": replace(settings, max_depth=4),
    }


def main() -> None:
    import colour
    import flip_evaluator

    from portray import _core
    from portray.compiler import compiled_scene
    from portray.display import DisplayOptions, load_profile
    from portray.pictures import Picture, device_codes
    from portray.rendering import RenderSettings, render_compiled
    from portray.spectral import BandLayout

    warnings.filterwarnings("ignore", module="colour")
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--size", type=int, default=256)
    options.add_argument("--runs", type=int, default=3)
    options.add_argument("--plot", default=str(Path(__file__).parent / "figures/time-vs-error.png"))
    options.add_argument("--scenes", default="glass8,everything,spotlit,csg-heavy,32-lights")
    options.add_argument("--crop", type=int, default=None)
    options.add_argument("--reference-bands", type=int, default=400)
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    size = arguments.size
    crop = min(arguments.crop or size, size)
    left = (size - crop) // 2
    window = (slice(left, left + crop), slice(left, left + crop))
    makers = {
        "glass8": lambda: compiled_scene(SCENES / "glass8.scn"),
        "everything": lambda: compiled_scene(SCENES / "everything.scn"),
        "spotlit": lambda: compiled_scene(SCENES / "spotlit.scn"),
        "csg-heavy": lambda: _core.compile_text(csg_heavy(), "csg-heavy.scn", "."),
        "32-lights": lambda: _core.compile_text(many_lights(), "32-lights.scn", "."),
        "spheres-10k": lambda: _core.compile_text(sphere_scene(10_000), "s10k.scn", "."),
        "spheres-100k": lambda: _core.compile_text(sphere_scene(100_000), "s100k.scn", "."),
    }
    srgb = load_profile("srgb")

    def lab_of(xyz: np.ndarray, white: np.ndarray) -> np.ndarray:
        result: np.ndarray = colour.XYZ_to_Lab(xyz / white[1], colour.XYZ_to_xy(white))
        return result

    def srgb_of(xyz: np.ndarray, white: np.ndarray) -> np.ndarray:
        codes = device_codes(Picture(xyz=xyz, white=white), srgb, DisplayOptions())
        result: np.ndarray = codes.astype(np.float32) / 255
        return result

    table: dict[str, list[tuple[str, float, float, float, float]]] = {}
    for name in arguments.scenes.split(","):
        compiled = makers[name]()
        reference_settings = RenderSettings(
            width=size * 8,
            height=size * 8,
            bands=BandLayout.equal(arguments.reference_bands),
            aa_threshold=None,
            max_depth=10,
            depth_threshold=0.0,
            region=(left * 8, left * 8, crop * 8, crop * 8),
        )
        reference = render_compiled(compiled, reference_settings)
        converged = reference.xyz.reshape(crop, 8, crop, 8, 3).mean(axis=(1, 3), dtype=np.float64)
        reference_lab = lab_of(converged, reference.white)
        reference_srgb = srgb_of(converged.astype(np.float32), reference.white)
        where = f", error on the central {crop}x{crop}" if crop < size else ""
        print(
            f"{name}: reference {reference.seconds:.1f} s ({arguments.reference_bands} bands)"
            f"{where}",
            flush=True,
        )
        rows = []
        for label, settings in variants(RenderSettings(width=size, height=size)).items():
            times = []
            for _ in range(arguments.runs):
                result = render_compiled(compiled, settings)  # type: ignore[arg-type]
                times.append(result.seconds)
            seen = np.ascontiguousarray(result.xyz[window])
            delta = colour.delta_E(
                reference_lab, lab_of(seen.astype(float), result.white), method="CIE 2000"
            )
            _, flip, _ = flip_evaluator.evaluate(reference_srgb, srgb_of(seen, result.white), "LDR")
            row = (
                label,
                statistics.median(times),
                float(delta.mean()),
                float(np.percentile(delta, 95)),
                float(flip),
            )
            rows.append(row)
            print(
                f"  {label:>28}: {row[1] * 1e3:7.1f} ms  ΔE00 mean {row[2]:.3f} p95 {row[3]:.3f}"
                f"  FLIP {row[4]:.4f}",
                flush=True,
            )
        table[name] = rows
    plot(Path(arguments.plot), table, size)
    print(f"plot: {arguments.plot}")


def pareto(rows: list[tuple[str, float, float, float, float]]) -> list[tuple[float, float]]:
    """The points no other beats on both time and mean ΔE00."""
    points = sorted((r[1], r[2]) for r in rows)
    front: list[tuple[float, float]] = []
    for time, error in points:
        if not front or error < front[-1][1]:
            front.append((time, error))
    return front


def plot(
    path: Path, table: dict[str, list[tuple[str, float, float, float, float]]], size: int
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = min(3, len(table))
    rows_count = -(-len(table) // columns)
    figure, axes = plt.subplots(rows_count, columns, figsize=(5.2 * columns, 4.3 * rows_count))
    flat = np.atleast_1d(axes).ravel()
    for axis, (name, rows) in zip(flat, table.items(), strict=False):
        for label, seconds, mean, _, _ in rows:
            kind = label.split(":")[0]
            marker = {"bands": "s", "samples": "D", "aa": "o"}.get(kind, "^")
            axis.loglog(seconds * 1e3, max(mean, 1e-4), marker, color="tab:blue", alpha=0.7)
            axis.annotate(
                label,
                (seconds * 1e3, max(mean, 1e-4)),
                fontsize=6,
                textcoords="offset points",
                xytext=(3, 2),
            )
        front = pareto(rows)
        axis.loglog(
            [t * 1e3 for t, _ in front],
            [max(e, 1e-4) for _, e in front],
            "k--",
            linewidth=1,
            label="Pareto front",
        )
        default = next(r for r in rows if r[0] == "default")
        axis.loglog(
            default[1] * 1e3,
            max(default[2], 1e-4),
            "*",
            color="tab:red",
            markersize=14,
            label="default",
        )
        axis.set_title(f"{name}, {size} x {size}")
        axis.set_xlabel("render time (ms)")
        axis.set_ylabel("mean ΔE00 against the reference")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7)
    for axis in flat[len(table) :]:
        axis.axis("off")
    save_figure(figure, path, dpi=100)


if __name__ == "__main__":
    main()
