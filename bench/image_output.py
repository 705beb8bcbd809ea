"""Image output on the shipped scenes: run-length LIBIMG sizes against the
expanded form, and how well DITHER and MCLUT show the 24-bit picture
(CIEDE2000 against it), with median cut's time.

Usage: python bench/image_output.py [--size 512] [--runs 5] [--sheet PNG]

The error is measured on what the display shows: code values through the
sRGB profile to XYZ, CIELAB relative to the display white. "pixel" compares
pixel by pixel; "seen" first blurs both pictures in linear light with a
Gaussian of 1 pixel (the eye blends neighbouring pixels, which is what
dithering relies on).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

SCENES = Path(__file__).resolve().parent.parent / "scenes"
SHIPPED = ["glass8.scn", "everything.scn", "spotlit.scn"]


def gaussian_blur(image, sigma: float = 1.0):  # type: ignore[no-untyped-def]
    import numpy as np

    radius = int(3 * sigma)
    offsets = np.arange(-radius, radius + 1)
    kernel = np.exp(-(offsets**2) / (2 * sigma**2))
    kernel /= kernel.sum()
    padded = np.pad(image, ((radius, radius), (0, 0), (0, 0)), mode="edge")
    rows = sum(k * padded[i : i + image.shape[0]] for i, k in enumerate(kernel))
    padded = np.pad(rows, ((0, 0), (radius, radius), (0, 0)), mode="edge")
    return sum(k * padded[:, i : i + image.shape[1]] for i, k in enumerate(kernel))


def main() -> None:
    import colour
    import numpy as np

    from portray.display import device_codes_to_xyz, load_profile, xyz_to_device_codes
    from portray.imageio import write_image
    from portray.libimg import encode_plane
    from portray.palette import diffused_dither, median_cut, ordered_dither
    from portray.rendering import RenderSettings, render

    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--size", type=int, default=512)
    options.add_argument("--runs", type=int, default=5)
    options.add_argument("--sheet", type=Path, default=None, help="write a contact sheet PNG")
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    profile = load_profile("srgb")
    white_xy = np.array(profile.white)

    def lab_of(codes: np.ndarray, seen: bool) -> np.ndarray:
        xyz = device_codes_to_xyz(codes, profile, 8, scene_white=None)
        if seen:
            xyz = gaussian_blur(xyz)
        return colour.XYZ_to_Lab(xyz, illuminant=white_xy)

    sheet_rows = []
    print(f"{arguments.size}x{arguments.size}, sRGB display")
    for name in SHIPPED:
        settings = RenderSettings(width=arguments.size, height=arguments.size)
        result = render(str(SCENES / name), settings)
        codes = xyz_to_device_codes(result.xyz, profile, result.white)
        # LIBIMG sizes.
        expanded = sum(len(encode_plane(codes[..., c], run_length=False)) for c in range(3))
        coded = sum(len(encode_plane(codes[..., c], run_length=True)) for c in range(3))
        share = coded / expanded
        print(f"{name}: LIBIMG run-length {coded} bytes = {share:.1%} of expanded {expanded}")
        # Quality of the 8-bit versions.
        methods = {
            "DITHER ordered": lambda c: ordered_dither(c, profile),
            "DITHER diffusion": diffused_dither,
            "MCLUT nearest": lambda c: median_cut(c),
            "MCLUT diffusion": lambda c: median_cut(c, diffusion=True),
        }
        reference = {seen: lab_of(codes, seen) for seen in (False, True)}
        shown_row = [codes]
        for label, method in methods.items():
            image = method(codes)
            shown = image.to_rgb()
            shown_row.append(shown)
            figures = []
            for seen in (False, True):
                delta = colour.delta_E(reference[seen], lab_of(shown, seen), method="CIE 2000")
                kind = "seen" if seen else "pixel"
                p95 = np.percentile(delta, 95)
                figures.append(f"{kind} mean {delta.mean():.2f} p95 {p95:.2f}")
            print(f"  {label:17s} {image.used:3d} colours  ΔE00 " + ", ".join(figures))
        times = []
        for _ in range(arguments.runs):
            started = time.perf_counter()
            median_cut(codes)
            times.append(time.perf_counter() - started)
        median = statistics.median(times)
        print(f"  median cut, palette and mapping: median {median:.3f} s of {arguments.runs}")
        sheet_rows.append(np.concatenate(shown_row, axis=1))
    if arguments.sheet:
        write_image(arguments.sheet, np.concatenate(sheet_rows, axis=0))
        print(
            f"wrote {arguments.sheet}: per scene, 24-bit, DITHER ordered, DITHER diffusion, "
            "MCLUT, MCLUT diffusion"
        )


if __name__ == "__main__":
    main()
