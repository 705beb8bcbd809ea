"""Spectral sampling against a dense reference: the 24 ColorChecker colours
as matte patches (and a white one, the scene white), lit by a white, an
incandescent-like (CIE A) and a fluorescent-like (CIE F2) light, rendered
with equal bands (the report's 8 among them) and with the optimised
sample rules, against 400 equal 1 nm bands. Prints, per layout and light,
mean / 95th percentile / max CIEDE2000 over the patches and the render time
at 512 x 512, and plots time against error.

Usage: python bench/spectral_study.py [--runs 3] [--plot bench/figures/spectral.png]
"""

from __future__ import annotations

import colorsys
import os
import statistics
import sys
import warnings
from pathlib import Path

import numpy as np
from common import bench_arguments, finish_axes, save_figure  # bench/ is on sys.path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
COLUMNS, ROWS = 6, 5  # 24 patches and a white one


# The lights as the results name them.
LIGHT_LABELS = {"incandescent": "incandescent (A)", "fluorescent": "fluorescent (F2)"}


def colours() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The ColorChecker in linear Rec.709, and the three lights' colours:
    those the optimised sample rules were fitted to."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
    from make_spectral_samples import colorchecker_and_lights

    patches, lights = colorchecker_and_lights()
    return patches, {LIGHT_LABELS.get(name, name): rgb for name, rgb in lights.items()}


def hsv(rgb: np.ndarray) -> str:
    h, s, v = colorsys.rgb_to_hsv(*(float(c) for c in rgb))
    return f"hsv({h:.6f}, {s:.6f}, {v:.6f})"


def scene(patches: np.ndarray, light: np.ndarray) -> str:
    lines = [
        "camera at (0, 0, 40)",
        "focal length 50",
        "ambient intensity 0 white",
        "background black",
        f"light beam intensity 1 {hsv(light)} at (0, 0, 1) toward (0, 0, 0)",
    ]
    everything = [*patches, np.ones(3)]
    for index, rgb in enumerate(everything):
        row, column = divmod(index, COLUMNS)
        x, y = (column - (COLUMNS - 1) / 2) * 2.2, ((ROWS - 1) / 2 - row) * 2.2
        lines.append(
            f"object is dullest roughest {hsv(rgb)} block at ({x}, {y}, 0) scale (1, 1, 0.1)"
        )
    return "\n".join(lines) + "\n"


def patch_xyz(xyz: np.ndarray, count: int) -> np.ndarray:
    """Each patch's centre pixel, in the scene's order."""
    height, width = xyz.shape[:2]
    # The camera sees the grid centred: patch centres by projection.
    focal = 50 / 18 * (width / 2)
    samples = []
    for index in range(count):
        row, column = divmod(index, COLUMNS)
        x, y = (column - (COLUMNS - 1) / 2) * 2.2, ((ROWS - 1) / 2 - row) * 2.2
        u = round(width / 2 + focal * x / 40 - 0.5)
        v = round(height / 2 - focal * y / 40 - 0.5)
        samples.append(xyz[v, u])
    return np.array(samples, dtype=float)


def main() -> None:
    import colour

    import portray
    from portray.rendering import RenderSettings
    from portray.spectral import BandLayout, SampleLayout

    warnings.filterwarnings("ignore", module="colour")
    arguments = bench_arguments(
        __doc__, runs=3, plot=str(Path(__file__).parent / "figures/spectral.png")
    )
    patches, lights = colours()
    layouts: dict[str, BandLayout | SampleLayout] = {
        **{f"{n} equal bands": BandLayout.equal(n) for n in (3, 4, 6, 8, 12, 16, 32)},
        **{f"{k} optimised samples": SampleLayout.optimised(k) for k in (4, 6, 8)},
    }
    reference_layout = BandLayout.equal(400)
    rows: list[tuple[str, float, dict[str, tuple[float, float, float]]]] = []
    for label, layout in layouts.items():
        found = {}
        for light_name, light in lights.items():
            text = scene(patches, light)

            def measure(bands: BandLayout | SampleLayout, text: str = text) -> np.ndarray:
                settings = RenderSettings(width=240, height=200, bands=bands, aa_threshold=None)
                result = portray.render_text(text, settings)
                return patch_xyz(result.xyz, len(patches) + 1)

            truth, estimate = measure(reference_layout), measure(layout)
            lab = []
            for values in (truth, estimate):
                white = values[-1]
                lab.append(colour.XYZ_to_Lab(values[:-1] / white[1], colour.XYZ_to_xy(white)))
            delta = colour.delta_E(lab[0], lab[1], method="CIE 2000")
            found[light_name] = (
                float(delta.mean()),
                float(np.percentile(delta, 95)),
                float(delta.max()),
            )
        # Time: the white-light scene at 512 x 512 with the default settings.
        times = []
        for _ in range(arguments.runs):
            result = portray.render_text(
                scene(patches, lights["white"]), RenderSettings(bands=layout)
            )
            times.append(result.seconds)
        rows.append((label, statistics.median(times), found))
    print(
        "layout, render time at 512x512 (median of "
        f"{arguments.runs}), then per light mean / p95 / max ΔE00 against 400 bands:"
    )
    for label, seconds, found in rows:
        parts = "; ".join(f"{n} {m:.3f} / {p:.3f} / {x:.2f}" for n, (m, p, x) in found.items())
        print(f"  {label:>22}: {seconds * 1e3:6.1f} ms; {parts}")
    plot(Path(arguments.plot), rows)
    print(f"plot: {arguments.plot}")


def plot(path: Path, rows: list[tuple[str, float, dict[str, tuple[float, float, float]]]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7.5, 4.8))
    for marker, kind in (("o", "equal bands"), ("s", "optimised samples")):
        chosen = [r for r in rows if r[0].endswith(kind)]
        worst = [max(v[0] for v in r[2].values()) for r in chosen]
        counts = [int(r[0].split()[0]) for r in chosen]
        axes.loglog(counts, worst, marker + "-", label=kind)
        for (_, seconds, _), count, error in zip(chosen, counts, worst, strict=True):
            axes.annotate(
                f"{seconds * 1e3:.0f} ms",
                (count, error),
                textcoords="offset points",
                xytext=(4, 4),
                fontsize=8,
            )
    axes.axhline(0.5, color="k", linestyle=":", label="target: mean ΔE00 0.5")
    finish_axes(
        axes,
        "ColorChecker patches: spectral sampling against 400 bands (1 nm)",
        "spectral values per ray (bands or samples); labels: time at 512 x 512",
        "mean ΔE00, worst of the three lights",
    )
    save_figure(figure, path)


if __name__ == "__main__":
    main()
