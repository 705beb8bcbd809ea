"""Distributed ray tracing, time against error (issue 22, item 6): for each
of the scenes with depth of field, sized lights and glossy surfaces, a
converged reference (--reference-spp rays per pixel; its convergence
checked against the render of half as many), then portray at 1, 2, 4, ...
--max-spp rays per pixel and in its adaptive mode (--spp-error at a few
targets, at most twice --max-spp rays), each with --light-samples points
drawn on every sized light at every hit (light-sample splitting; the
reference takes --reference-light-samples), and POV-Ray 3.7 on the same scene
(bench/pov_scene.py's focal_blur, area_light and micro-normals, sampled at
the levels of bench/drt_pov.py) against its own converged picture, since
the two renderers' optics differ. Each render is timed (--clock wall:
portray's own render timer, POV-Ray's "Trace Time"; --clock cpu: the CPU
seconds of all threads, portray's process around its render call,
POV-Ray's trace's; both use every core; the fastest of --runs, the machine
being shared; the other clock is printed too) and compared with its reference on
16-bit sRGB pictures: mean CIEDE2000 over pixels (CIE Lab, D65) and mean
FLIP (flip-evaluator, LDR). Prints the curves, the error each POV-Ray
setting reaches and portray's at the same time, and the time portray takes
for POV-Ray's error (both read off portray's curve, log-log interpolated);
plots time against error and writes a contact sheet.

The references (portray's and its half, POV-Ray's) are computed once and
kept in --cache (a folder; the key is the scene's text, the size and the
reference's settings, or POV-Ray's scene text and flags), so that reruns do
not pay them; an empty --cache keeps nothing. portray's adaptive targets are
--spp-errors (its luminance rule, `--spp-error`) and --spp-lab-errors (its
colour rule, RenderSettings.spp_lab_error, in ΔE*ab; an empty list skips
either); "portray for that error" is read off each of its curves (--spp,
--spp-error, spp_lab_error), and the best of them is named.

Usage: python bench/drt_time_vs_error.py [--size 128] [--reference-spp 4096]
       [--max-spp 512] [--runs 2] [--scenes dof,soft-shadows,glossy,distributed]
       [--spp-errors 0.2,0.1,0.05,0.02,0.01] [--spp-lab-errors 4,2,1,0.5,0.25]
       [--light-samples 1] [--clock cpu]
       [--reference-light-samples 1] [--cache /tmp/drt-references]
       [--plot bench/figures/drt-time-vs-error.png] [--sheet bench/figures/drt-pictures.png]
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import tempfile
import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import drt_pov
import numpy as np
from common import bench_arguments, finish_axes, save_figure, write_sheet

HERE = Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"
WHITE_D65 = (0.3127, 0.3290)
# portray's curves: the label's start and the name the table gives it.
CURVES = (("spp ", "--spp"), ("spp-error ", "--spp-error"), ("spp-lab-error ", "spp_lab_error"))


@dataclass(frozen=True)
class Point:
    """One render: what it was, its seconds and its errors."""

    label: str
    seconds: float
    delta_e: float
    flip: float


def lab(picture: np.ndarray) -> np.ndarray:
    """CIE Lab (D65) of an sRGB picture in [0, 1]."""
    import colour

    linear = colour.cctf_decoding(np.asarray(picture, dtype=float), function="sRGB")
    xyz = colour.RGB_to_XYZ(linear, "sRGB", apply_cctf_decoding=False)
    result: np.ndarray = colour.XYZ_to_Lab(xyz, np.array(WHITE_D65))
    return result


def errors(reference: np.ndarray, picture: np.ndarray) -> tuple[float, float]:
    """Mean CIEDE2000 and mean FLIP of ``picture`` against ``reference``
    (sRGB in [0, 1])."""
    import colour
    import flip_evaluator  # type: ignore[import-untyped]

    delta = colour.delta_E(lab(reference), lab(picture), method="CIE 2000")
    _, flip, _ = flip_evaluator.evaluate(
        reference.astype(np.float32), picture.astype(np.float32), "LDR"
    )
    return float(delta.mean()), float(flip)


def portray_srgb(result: Any) -> np.ndarray:
    """A render's 16-bit sRGB picture in [0, 1]."""
    from portray.display import DisplayOptions, load_profile
    from portray.pictures import Picture, device_codes

    codes = device_codes(
        Picture(xyz=result.xyz, white=result.white), load_profile("srgb"), DisplayOptions(), 16
    )
    picture: np.ndarray = codes.astype(float) / 65535
    return picture


def at_time(points: list[Point], seconds: float, curve_name: str = "spp ") -> float | None:
    """portray's mean ΔE00 at ``seconds`` on its curve whose labels start
    with ``curve_name`` (log-log interpolation; None outside the curve)."""
    curve = sorted((p.seconds, p.delta_e) for p in points if p.label.startswith(curve_name))
    for (t0, e0), (t1, e1) in itertools.pairwise(curve):
        if t0 <= seconds <= t1 and min(e0, e1) > 0:
            share = math.log(seconds / t0) / math.log(t1 / t0) if t1 > t0 else 0.0
            return math.exp(math.log(e0) + share * math.log(e1 / e0))
    return None


def for_error(points: list[Point], error: float, curve_name: str = "spp ") -> float | None:
    """The seconds portray's curve (labels starting with ``curve_name``)
    takes to reach ``error``."""
    curve = sorted((p.delta_e, p.seconds) for p in points if p.label.startswith(curve_name))
    for (e0, t0), (e1, t1) in itertools.pairwise(curve):
        if e0 <= error <= e1 and e0 > 0:
            share = math.log(error / e0) / math.log(e1 / e0) if e1 > e0 else 0.0
            return math.exp(math.log(t0) + share * math.log(t1 / t0))
    return None


def plot(
    path: Path, table: dict[str, tuple[list[Point], list[Point]]], size: str, clock: str
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(2, len(table), figsize=(4.6 * len(table), 8), squeeze=False)
    for column, (name, (mine, theirs)) in enumerate(table.items()):
        for row, (metric, label) in enumerate((("delta_e", "mean ΔE00"), ("flip", "mean FLIP"))):
            axis = axes[row][column]
            curves = [
                ([p for p in mine if p.label.startswith(start)], style, f"portray, {name}")
                for (start, name), style in zip(CURVES, ("o-", "s--", "d:"), strict=True)
            ]
            for points, style, legend in (*curves, (theirs, "^-", "POV-Ray 3.7")):
                if points:
                    axis.loglog(
                        [p.seconds for p in points],
                        [max(getattr(p, metric), 1e-4) for p in points],
                        style,
                        label=legend,
                    )
            finish_axes(
                axis, f"{name}, {size}", f"render time ({clock} s)", f"{label} against reference"
            )
    save_figure(figure, path, dpi=100)


def splitting(settings: Any, light_samples: int) -> Any:
    """``settings`` (a RenderSettings) with ``light_samples``, named only when
    not the default (so that the script also runs on a build without it)."""
    return settings if light_samples == 1 else replace(settings, light_samples=light_samples)


def cached(folder: str, key: str, make: Any) -> Any:
    """``make()``'s value (a dictionary of arrays and numbers, kept as an
    .npz) under ``key`` in ``folder``: made once, then read (no folder: made
    every time)."""
    if not folder:
        return make()
    digest = hashlib.sha256(key.encode()).hexdigest()[:24]
    path = Path(folder) / f"{digest}.npz"
    if path.exists():
        with np.load(path) as stored:
            return {name: stored[name] for name in stored.files}
    value = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path.with_suffix(".part.npz"), **value)
    path.with_suffix(".part.npz").replace(path)
    return value


def portray_references(compiled: Any, settings: Any, spp: int) -> dict[str, Any]:
    """portray's reference of ``compiled`` at ``spp`` rays per pixel and its
    half (16-bit sRGB pictures), and the reference's seconds."""
    from portray.rendering import render_compiled

    full = render_compiled(compiled, replace(settings, spp=spp))
    halved = render_compiled(compiled, replace(settings, spp=spp // 2))
    return {
        "reference": portray_srgb(full),
        "half": portray_srgb(halved),
        "seconds": np.float64(full.seconds),
    }


def pov_reference(pov: Path, width: int, folder: Path, flags: tuple[str, ...]) -> dict[str, Any]:
    """POV-Ray's converged picture of the scene in ``pov``, and its seconds."""
    from portray.imageio import read_image

    seconds = drt_pov.run_povray_timed(pov, width, folder / "reference.png", (*flags, "+FN16"))[0]
    return {
        "reference": read_image(folder / "reference.png")[0][..., :3],
        "seconds": np.float64(seconds),
    }


def portray_key(scene_path: Path, size: str, spp: int, light_samples: int) -> str:
    """The cache key of portray's reference of a scene."""
    return json.dumps(["portray", scene_path.read_text(), size, spp, light_samples])


def main() -> None:
    from portray.compiler import compiled_scene
    from portray.imageio import read_image
    from portray.rendering import RenderSettings, render_compiled

    warnings.filterwarnings("ignore", module="colour")
    arguments = bench_arguments(
        __doc__,
        needs_povray=True,
        size=128,
        reference_spp=4096,
        max_spp=512,
        spp_errors="0.2,0.1,0.05,0.02,0.01",
        spp_lab_errors="4,2,1,0.5,0.25",
        cache="/tmp/drt-references",
        clock="cpu",
        light_samples=1,
        reference_light_samples=1,
        runs=2,
        scenes="dof,soft-shadows,glossy,distributed",
        plot=str(HERE / "figures/drt-time-vs-error.png"),
        sheet=str(HERE / "figures/drt-pictures.png"),
    )
    width = height = arguments.size
    size = f"{width}x{height}"
    table: dict[str, tuple[list[Point], list[Point]]] = {}
    sheet_rows = []
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        for scene in arguments.scenes.split(","):
            compiled = compiled_scene(SCENES / f"{scene}.scn")
            converging = splitting(
                RenderSettings(width=width, height=height), arguments.reference_light_samples
            )

            stored = cached(
                arguments.cache,
                portray_key(
                    SCENES / f"{scene}.scn",
                    size,
                    arguments.reference_spp,
                    arguments.reference_light_samples,
                ),
                functools.partial(
                    portray_references, compiled, converging, arguments.reference_spp
                ),
            )
            reference = stored["reference"]
            base = splitting(RenderSettings(width=width, height=height), arguments.light_samples)
            half_error = errors(reference, stored["half"])
            print(
                f"{scene}: reference {arguments.reference_spp} spp in "
                f"{float(stored['seconds']):.1f} s; {arguments.reference_spp // 2} spp against it: "
                f"ΔE00 {half_error[0]:.4f}, FLIP {half_error[1]:.4f}",
                flush=True,
            )
            settings: dict[str, Any] = {}
            spp = 1
            while spp <= arguments.max_spp:
                settings[f"spp {spp}"] = replace(base, spp=spp)
                spp *= 2
            for target in (float(value) for value in arguments.spp_errors.split(",") if value):
                settings[f"spp-error {target:g}"] = replace(
                    base, spp=arguments.max_spp * 2, spp_error=target
                )
            for target in (float(value) for value in arguments.spp_lab_errors.split(",") if value):
                settings[f"spp-lab-error {target:g}"] = replace(
                    base, spp=arguments.max_spp * 2, spp_lab_error=target
                )
            mine = []
            shown = {}
            for label, chosen in settings.items():
                walls, cpus = [], []
                for _ in range(arguments.runs):
                    started = time.process_time()
                    result = render_compiled(compiled, chosen)
                    cpus.append(time.process_time() - started)
                    walls.append(result.seconds)
                picture = portray_srgb(result)
                shown[label] = picture
                clocks = {"wall": min(walls), "cpu": min(cpus)}
                point = Point(label, clocks[arguments.clock], *errors(reference, picture))
                mine.append(point)
                print(
                    f"  portray {label:>18}: {point.seconds:8.3f} s  ΔE00 {point.delta_e:.4f}  "
                    f"FLIP {point.flip:.4f}  (wall {clocks['wall']:.3f} s, "
                    f"CPU {clocks['cpu']:.3f} s; "
                    f"{result.counters['primary_rays'] / (width * height):.1f} rays a pixel)",
                    flush=True,
                )
            pov = folder / f"{scene}.pov"
            scene_dict = compiled.to_dict()
            converged = drt_pov.reference(scene_dict)
            pov.write_text(drt_pov.pov_variant(scene_dict, width, height, converged))
            pov_text_converged = pov.read_text()

            pov_stored = cached(
                arguments.cache,
                json.dumps(["povray", pov_text_converged, width, list(converged.flags)]),
                functools.partial(pov_reference, pov, width, folder, converged.flags),
            )
            pov_reference_picture = pov_stored["reference"]
            pov_seconds = float(pov_stored["seconds"])
            print(f"  POV-Ray reference: {pov_seconds:.1f} s", flush=True)
            theirs = []
            pov_shown = None
            for level in drt_pov.levels(scene_dict):
                pov.write_text(drt_pov.pov_variant(scene_dict, width, height, level))
                timed = [
                    drt_pov.run_povray_timed(
                        pov, width, folder / "test.png", (*level.flags, "+FN16")
                    )
                    for _ in range(arguments.runs)
                ]
                clocks = {"wall": min(t[0] for t in timed), "cpu": min(t[1] for t in timed)}
                picture = read_image(folder / "test.png")[0][..., :3]
                point = Point(
                    level.label, clocks[arguments.clock], *errors(pov_reference_picture, picture)
                )
                theirs.append(point)
                pov_shown = pov_shown if pov_shown is not None else picture
                same_time = [at_time(mine, point.seconds, start) for start, _ in CURVES]
                same_error = [for_error(mine, point.delta_e, start) for start, _ in CURVES]
                reached = [
                    (seconds, name)
                    for seconds, (_, name) in zip(same_error, CURVES, strict=True)
                    if seconds is not None
                ]
                best = (
                    f"best {min(reached)[1]} {min(reached)[0] / point.seconds:.2f}x POV-Ray's time"
                    if reached
                    else "off every curve"
                )

                def shown_error(value: float | None) -> str:
                    return f"ΔE00 {value:.4f}" if value is not None else "off"

                def shown_seconds(value: float | None) -> str:
                    return f"{value:.3f} s" if value is not None else "off"

                print(
                    f"  POV-Ray {level.label:>26}: {point.seconds:8.3f} s  ΔE00 "
                    f"{point.delta_e:.4f}  FLIP {point.flip:.4f}  (wall {clocks['wall']:.3f} s, "
                    f"CPU {clocks['cpu']:.3f} s); portray at that time "
                    f"({', '.join(name for _, name in CURVES)}): "
                    f"{', '.join(shown_error(value) for value in same_time)}; for that error: "
                    f"{', '.join(shown_seconds(value) for value in same_error)}; {best}",
                    flush=True,
                )
            table[scene] = (mine, theirs)
            sheet_rows.append(
                np.concatenate(
                    [
                        reference,
                        shown["spp 4"],
                        shown[f"spp {min(64, arguments.max_spp)}"],
                        pov_reference_picture,
                        pov_shown if pov_shown is not None else pov_reference_picture,
                    ],
                    axis=1,
                )
            )
    plot(Path(arguments.plot), table, size, arguments.clock)
    print(f"plot: {arguments.plot}")
    write_sheet(
        arguments.sheet,
        sheet_rows,
        0,
        "per scene: portray reference, 4 spp, 64 spp; POV-Ray reference, its lowest level",
    )


if __name__ == "__main__":
    main()
