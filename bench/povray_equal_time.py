"""Error at equal time, portray against POV-Ray 3.7: each renderer's own
converged picture is its reference (portray: 400 equal 1 nm bands, 8 x 8
samples per pixel, no adaptive depth cut; POV-Ray: +AM1 +A0.0 +R8, every
pixel an 8 x 8 grid), and each is rendered with a few settings that trade
time for error. For POV-Ray's default-like setting (+AM1 +A0.1 +R3) the
script picks the most accurate portray setting that took no longer and
compares their errors (mean CIEDE2000 over pixels, on the sRGB pictures).
The pictures are 16-bit (POV-Ray +FN16) unless --bits 8: in 8-bit ones a
shift of a hundredth of a code step flips codes over whole flat areas, and
those flips, not the rendering, make most of an error below 0.1.

Usage: python bench/povray_equal_time.py [--size 256] [--runs 3] [--bits 16]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
from machine import describe_machine  # bench/ is on sys.path when run as a script
from pov_scene import pov_text
from povray_scenes import run_povray
from time_vs_error import csg_heavy

HERE = Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"
POV_SETTINGS = {
    "+AM1 +A0.1 +R3 (as bench/povray_scenes.py)": ("+AM1", "+A0.1", "+R3"),
    "+AM2 +A0.05 +R3": ("+AM2", "+A0.05", "+R3"),
    "no anti-aliasing": ("-A",),
}


def main() -> None:
    import colour

    from portray import _core
    from portray.compiler import compiled_scene
    from portray.display import DisplayOptions, load_profile
    from portray.imageio import read_image
    from portray.pictures import Picture, device_codes
    from portray.rendering import RenderSettings, render_compiled
    from portray.spectral import BandLayout

    warnings.filterwarnings("ignore", module="colour")
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--size", type=int, default=256)
    options.add_argument("--runs", type=int, default=3)
    options.add_argument("--bits", type=int, choices=(8, 16), default=16)
    arguments = options.parse_args()
    bits = arguments.bits
    depth = ("+FN16",) if bits == 16 else ()
    if shutil.which("povray") is None:
        sys.exit("povray is not installed (Debian: apt-get install povray)")
    print(f"machine: {describe_machine()}")
    size = arguments.size
    srgb = load_profile("srgb")
    white_point = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]

    def lab(picture: np.ndarray) -> np.ndarray:
        linear = colour.cctf_decoding(np.asarray(picture, dtype=float), function="sRGB")
        xyz = colour.RGB_to_XYZ(linear, "sRGB", apply_cctf_decoding=False)
        result: np.ndarray = colour.XYZ_to_Lab(xyz, white_point)
        return result

    def picture_of(result: object) -> np.ndarray:
        codes = device_codes(
            Picture(xyz=result.xyz, white=result.white),  # type: ignore[attr-defined]
            srgb,
            DisplayOptions(),
            bits,
        )
        return codes.astype(float) / ((1 << bits) - 1)

    scenes = {
        "glass8": compiled_scene(SCENES / "glass8.scn"),
        "everything": compiled_scene(SCENES / "everything.scn"),
        "spotlit": compiled_scene(SCENES / "spotlit.scn"),
        "csg-heavy": _core.compile_text(csg_heavy(), "csg-heavy.scn", "."),
    }
    base = RenderSettings(width=size, height=size)
    portray_settings = {
        "no anti-aliasing": replace(base, aa_threshold=None),
        "default": base,
        "aa threshold 0.01": replace(base, aa_threshold=0.01),
        "aa depth 2": replace(base, aa_depth=2),
        "aa depth 2, threshold 0.02": replace(base, aa_depth=2, aa_threshold=0.02),
        "aa depth 2, threshold 0.01": replace(base, aa_depth=2, aa_threshold=0.01),
        "aa depth 3": replace(base, aa_depth=3),
        "aa depth 3, threshold 0.02": replace(base, aa_depth=3, aa_threshold=0.02),
        "aa depth 3, threshold 0.01": replace(base, aa_depth=3, aa_threshold=0.01),
        "aa depth 4, threshold 0.02": replace(base, aa_depth=4, aa_threshold=0.02),
    }
    print(
        f"{size}x{size}, {bits}-bit pictures; mean ΔE00 against each renderer's own converged "
        "picture; "
        f"times median of {arguments.runs}"
    )
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        for label, compiled in scenes.items():
            # portray: its converged picture, then each setting.
            heavy = RenderSettings(
                width=size * 8,
                height=size * 8,
                bands=BandLayout.equal(400),
                aa_threshold=None,
                depth_threshold=0.0,
            )
            converged = render_compiled(compiled, heavy)
            converged = replace(
                converged,
                xyz=converged.xyz.reshape(size, 8, size, 8, 3).mean(axis=(1, 3)).astype(np.float32),
            )
            reference = lab(picture_of(converged))
            mine = {}
            for setting, settings in portray_settings.items():
                times = []
                for _ in range(arguments.runs):
                    result = render_compiled(compiled, settings)
                    times.append(result.seconds)
                delta = colour.delta_E(reference, lab(picture_of(result)), method="CIE 2000")
                mine[setting] = (statistics.median(times), float(delta.mean()))
            # POV-Ray: the same, from the converted scene.
            pov = folder / f"{label}.pov"
            pov.write_text(pov_text(compiled.to_dict(), size, size))
            run_povray(pov, size, folder / "converged.png", ("+AM1", "+A0.0", "+R8", *depth))
            pov_reference = lab(read_image(folder / "converged.png")[0][..., :3])
            theirs = {}
            for setting, flags in POV_SETTINGS.items():
                times = [
                    run_povray(pov, size, folder / "test.png", (*flags, *depth))[0]
                    for _ in range(arguments.runs)
                ]
                picture = read_image(folder / "test.png")[0][..., :3]
                delta = colour.delta_E(pov_reference, lab(picture), method="CIE 2000")
                theirs[setting] = (statistics.median(times), float(delta.mean()))
            print(f"  {label}:")
            for setting, (seconds, error) in mine.items():
                print(f"    portray {setting:>30}: {seconds * 1e3:7.1f} ms  ΔE00 {error:.3f}")
            for setting, (seconds, error) in theirs.items():
                print(f"    POV-Ray {setting:>30}: {seconds * 1e3:7.1f} ms  ΔE00 {error:.3f}")
            budget, their_error = theirs[next(iter(POV_SETTINGS))]
            within = [(e, s) for s, (t, e) in mine.items() if t <= budget]
            if within:
                best_error, best = min(within)
                verdict = "lower" if best_error < their_error else "HIGHER"
                print(
                    f"    at POV-Ray's {budget * 1e3:.0f} ms: portray '{best}' ΔE00 "
                    f"{best_error:.3f} against POV-Ray's {their_error:.3f} ({verdict})"
                )
            else:
                print(f"    no portray setting finished within POV-Ray's {budget * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
