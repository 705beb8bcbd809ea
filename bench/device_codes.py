"""Scene XYZ to device codes: the one Rust pass (`portray._core.device_codes`,
what `xyz_to_device_codes` runs) against the numpy pipeline it reproduces,
side by side, on spotlit's render at 512 x 512 and tiled to 4096 x 4096, in
8 and 16 bits; every result checked bit-identical to numpy's.

Usage: python bench/device_codes.py [--runs 5]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from machine import describe_machine  # bench/ is on sys.path when run as a script

from portray.compiler import compiled_scene
from portray.display import load_profile, quantize, xyz_to_device_codes
from portray.display.pipeline import CHUNK_PIXELS, xyz_to_device_linear
from portray.display.transfer import code_thresholds, encode_channels
from portray.rendering import RenderSettings, render_compiled

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def numpy_codes(xyz: np.ndarray, bits: int) -> np.ndarray:
    """The numpy pipeline, a million pixels at a time as the fast path goes."""
    profile = load_profile("srgb")
    flat = xyz.reshape(-1, 3)
    parts = [
        quantize(
            encode_channels(
                xyz_to_device_linear(flat[start : start + CHUNK_PIXELS], profile),
                profile.transfers,
            ),
            bits,
        )
        for start in range(0, len(flat), CHUNK_PIXELS)
    ]
    return np.concatenate(parts).reshape(xyz.shape)


def main() -> None:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--runs", type=int, default=5)
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    profile = load_profile("srgb")
    rendered = render_compiled(
        compiled_scene(SCENES / "spotlit.scn"), RenderSettings(width=512, height=512)
    ).xyz
    pictures = {"512x512": rendered, "4096x4096 (tiled)": np.tile(rendered, (8, 8, 1))}
    for bits in (8, 16):
        start = time.perf_counter()
        code_thresholds(profile.transfers[0], bits)
        took = (time.perf_counter() - start) * 1e3
        print(f"{bits}-bit code thresholds of the sRGB curve, once a process: {took:.1f} ms")
    print(f"spotlit's render, sRGB; medians of {arguments.runs} alternating runs:")
    for name, xyz in pictures.items():
        for bits in (8, 16):
            times: dict[str, list[float]] = {"rust": [], "numpy": []}
            for _ in range(arguments.runs):
                start = time.perf_counter()
                fast = xyz_to_device_codes(xyz, profile, bits=bits)
                times["rust"].append(time.perf_counter() - start)
                start = time.perf_counter()
                slow = numpy_codes(xyz, bits)
                times["numpy"].append(time.perf_counter() - start)
            same = np.array_equal(fast, slow)
            rust, numpy = (statistics.median(times[key]) for key in ("rust", "numpy"))
            print(
                f"  {name:>18} {bits:>2}-bit: Rust pass {rust * 1e3:8.1f} ms, "
                f"numpy {numpy * 1e3:8.1f} ms, ratio {rust / numpy:.3f}, bit-identical {same}"
            )


if __name__ == "__main__":
    main()
