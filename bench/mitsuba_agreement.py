"""portray against Mitsuba 3 (scalar_spectral, hdrfilm in XYZ) where both
compute the same thing: the scenes of bench/mitsuba/, written for Mitsuba by
bench/mitsuba_scenes.py and traced there by bench/mitsuba_integrator.py (the
light paths portray traces). Mitsuba renders each scene --runs times with
different seeds; their mean is its estimate and their spread its standard
error per pixel. portray renders with 400 bands of 1 nm and no adaptive
depth cut, the Whitted scenes supersampled (below), the distributed ones at
--portray-spp rays per pixel. Both are divided by their own white (their CIE
tables differ by 0.1%).

Per scene, over the lit pixels (Mitsuba's Y above 1% of its 99th
percentile): the mean ratio of portray's Y to Mitsuba's (and of X and Z),
the spread of that ratio against the relative standard error, and z =
(portray - Mitsuba) / standard error. The standard error is Mitsuba's (of
the mean of its runs) together with, for the Whitted scenes, portray's own
estimated error: they are rendered with one ray per pixel centre at k and
at 2k times the size (k = --supersample), block-averaged (a box filter,
as Mitsuba's), and the finer grid's error taken as the difference of the
two (about it on edges, where a grid's error falls as 1 / k; near 0 where
the picture is smooth). z's RMS is sqrt((R-1)/(R-3)) for R runs (Student's
t) when portray agrees within the noise, less on edges. Writes a figure:
each scene's two pictures, the ratio and z.

Usage: python bench/mitsuba_agreement.py [--width 128] [--height 96] [--spp 32] [--runs 8]
       [--supersample 8] [--portray-spp 1024] [--cases all]
       [--figure bench/figures/mitsuba-agreement.png]
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from common import bench_arguments, save_figure  # bench/ is on sys.path when run as a script

HERE = Path(__file__).resolve().parent
CASES = HERE / "mitsuba"
# The scenes traced by the Whitted tracer (supersampled); the others by the
# distributed sampler (--portray-spp).
WHITTED = (
    "point-falloff",
    "spot-falloff",
    "fresnel-mirror",
    "refraction",
    "total-internal-reflection",
    "absorption",
    "fog",
)
DISTRIBUTED = ("thin-lens", "sphere-light", "rough-conductor")


def mitsuba_white() -> np.ndarray:
    """Mitsuba's XYZ of a flat spectrum of 1: its CIE 1931 table over
    360-830 nm, integrated (trapezoids at 0.1 nm) and normalised as its film
    does."""
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    wavelengths = np.arange(mi.MI_CIE_MIN, mi.MI_CIE_MAX + 0.05, 0.1)
    table = np.array([list(mi.cie1931_xyz(mi.Float(w))) for w in wavelengths])
    white: np.ndarray = np.trapezoid(table, wavelengths, axis=0) * mi.MI_CIE_Y_NORMALIZATION
    return white


def portray_picture(
    compiled: Any, width: int, height: int, supersample: int, spp: int | None
) -> tuple[np.ndarray, np.ndarray | None, float]:
    """portray's XYZ relative to its white, an estimate of its error
    (Whitted scenes) and the render's seconds (of the finer grid)."""
    from portray.rendering import RenderSettings, render_compiled
    from portray.spectral import BandLayout

    exact: dict[str, Any] = {"bands": BandLayout.equal(400), "depth_threshold": 0.0}
    if spp is not None:
        result = render_compiled(
            compiled, RenderSettings(width=width, height=height, spp=spp, **exact)
        )
        return np.asarray(result.xyz, dtype=float) / result.white, None, result.seconds
    pictures, seconds = [], 0.0
    for k in (supersample, 2 * supersample):
        settings = RenderSettings(width=width * k, height=height * k, aa_threshold=None, **exact)
        result = render_compiled(compiled, settings)
        samples = np.asarray(result.xyz, dtype=float).reshape(height, k, width, k, 3)
        pictures.append(samples.mean(axis=(1, 3)) / result.white)
        seconds = result.seconds
    # A regular grid's error falls as 1 / k on an edge and faster where the
    # picture is smooth: the finer grid's is about the two grids' difference.
    coarse, fine = pictures
    return fine, np.abs(fine - coarse), seconds


def mitsuba_pictures(
    scene: dict[str, Any], width: int, height: int, spp: int, runs: int
) -> tuple[np.ndarray, float]:
    """``runs`` Mitsuba renders with seeds 1 to ``runs`` (XYZ relative to
    its white) and the seconds of one."""
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral
    from mitsuba_integrator import PortrayPaths
    from mitsuba_scenes import mitsuba_scene, spectrum

    media = {}
    for index, node in enumerate(scene["objects"]):
        transparency = scene["materials"][node["material"]]["transparency"]
        if transparency is not None:
            half, refractive_index = transparency
            media[f"shape_{index}"] = (float(refractive_index), math.log(2) / float(half))
    integrator = PortrayPaths(media, scene["fog"], spectrum(scene["background"]))
    loaded = mi.load_dict(mitsuba_scene(scene, width, height, spp, 0, integrator))
    white = mitsuba_white()
    pictures = []
    started = time.perf_counter()
    for seed in range(1, runs + 1):
        picture = np.array(mi.render(loaded, seed=mi.UInt32(seed), spp=spp), dtype=np.float64)
        pictures.append(picture / white)
    return np.stack(pictures), (time.perf_counter() - started) / runs


def agreement(
    mine: np.ndarray, theirs: np.ndarray, mine_error: np.ndarray | None
) -> tuple[dict[str, float], np.ndarray, np.ndarray, np.ndarray]:
    """The statistics of one scene, its ratio and z images and the mask."""
    runs = theirs.shape[0]
    mean = theirs.mean(axis=0)
    error = theirs.std(axis=0, ddof=1) / math.sqrt(runs)
    if mine_error is not None:
        error = np.hypot(error, mine_error)
    y, y_mine, y_error = mean[..., 1], mine[..., 1], error[..., 1]
    lit = y > 0.01 * np.percentile(y, 99)
    mask = lit & (y_error > 0)
    ratio = np.where(lit, y_mine / np.maximum(y, 1e-30), np.nan)
    z = np.where(mask, (y_mine - y) / np.maximum(y_error, 1e-30), np.nan)
    relative_error = y_error[mask] / y[mask]
    stats = {
        "pixels": float(mask.sum()),
        "ratio_x": float(mine[..., 0][mask].sum() / mean[..., 0][mask].sum()),
        "ratio_y": float(y_mine[mask].sum() / y[mask].sum()),
        "ratio_z": float(mine[..., 2][mask].sum() / mean[..., 2][mask].sum()),
        "ratio_spread": float(np.std(ratio[mask])),
        "relative_error": float(np.sqrt(np.mean(relative_error**2))),
        "z_rms": float(np.sqrt(np.mean(z[mask] ** 2))),
        "z_mean": float(np.mean(z[mask])),
        "z_over_3": float(np.mean(np.abs(z[mask]) > 3)),
        "expected_z_rms": math.sqrt((runs - 1) / (runs - 3)),
    }
    return stats, ratio, z, mask


def srgb(xyz: np.ndarray) -> np.ndarray:
    """8-bit sRGB of an XYZ picture relative to white E, through portray's
    own display path."""
    from portray.display import DisplayOptions, load_profile
    from portray.pictures import Picture, device_codes

    codes = device_codes(
        Picture(xyz=xyz.astype(np.float32), white=np.ones(3)),
        load_profile("srgb"),
        DisplayOptions(),
    )
    result: np.ndarray = codes.astype(np.float32) / 255
    return result


Row = tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def figure(path: Path, rows: list[Row]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot, axes = plt.subplots(len(rows), 4, figsize=(13, 2.75 * len(rows)), squeeze=False)
    for line, (name, mine, theirs, ratio, z) in zip(axes, rows, strict=True):
        line[0].imshow(srgb(mine))
        line[0].set_title(f"{name}: portray", fontsize=9)
        line[1].imshow(srgb(theirs))
        line[1].set_title("Mitsuba 3 (mean of runs)", fontsize=9)
        shown = line[2].imshow(ratio, cmap="RdBu", vmin=0.9, vmax=1.1)
        line[2].set_title("Y ratio portray / Mitsuba", fontsize=9)
        plot.colorbar(shown, ax=line[2], fraction=0.04)
        shown = line[3].imshow(z, cmap="RdBu", vmin=-4, vmax=4)
        line[3].set_title("z = difference / Mitsuba's std. error", fontsize=9)
        plot.colorbar(shown, ax=line[3], fraction=0.04)
        for axis in line:
            axis.set_xticks([])
            axis.set_yticks([])
    save_figure(plot, path, dpi=90)


def main() -> None:
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    from portray.compiler import compiled_scene

    warnings.filterwarnings("ignore", module="colour")
    mi.set_variant("scalar_spectral")
    mi.set_log_level(mi.LogLevel.Error)
    arguments = bench_arguments(
        __doc__,
        width=128,
        height=96,
        spp=32,
        runs=8,
        supersample=8,
        portray_spp=1024,
        cases="all",
        figure=str(HERE / "figures/mitsuba-agreement.png"),
    )
    names = WHITTED + DISTRIBUTED if arguments.cases == "all" else arguments.cases.split(",")
    width, height = arguments.width, arguments.height
    print(
        f"Mitsuba {mi.__version__} scalar_spectral, {width}x{height}, {arguments.runs} runs of "
        f"{arguments.spp} spp; portray 400 bands, Whitted scenes {2 * arguments.supersample}^2 "
        f"samples per pixel, distributed ones {arguments.portray_spp} spp"
    )
    print(
        "| scene | pixels | ratio X | ratio Y | ratio Z | ratio spread | rel. SE "
        "| z RMS (expected) | z mean | abs z > 3 | portray s | Mitsuba s/run |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows: list[Row] = []
    for name in names:
        compiled = compiled_scene(CASES / f"{name}.scn")
        spp = None if name in WHITTED else arguments.portray_spp
        mine, mine_error, mine_seconds = portray_picture(
            compiled, width, height, arguments.supersample, spp
        )
        theirs, their_seconds = mitsuba_pictures(
            compiled.to_dict(), width, height, arguments.spp, arguments.runs
        )
        stats, ratio, z, _ = agreement(mine, theirs, mine_error)
        print(
            f"| {name} | {stats['pixels']:.0f} | {stats['ratio_x']:.4f} | {stats['ratio_y']:.4f} "
            f"| {stats['ratio_z']:.4f} | {stats['ratio_spread']:.4f} "
            f"| {stats['relative_error']:.4f} | {stats['z_rms']:.2f} "
            f"({stats['expected_z_rms']:.2f}) | {stats['z_mean']:+.2f} "
            f"| {100 * stats['z_over_3']:.1f}% | {mine_seconds:.1f} | {their_seconds:.1f} |",
            flush=True,
        )
        rows.append((name, mine, theirs.mean(axis=0), ratio, z))
    figure(Path(arguments.figure), rows)
    print(f"figure: {arguments.figure}")


if __name__ == "__main__":
    main()
