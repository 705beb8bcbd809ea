"""Peak memory of converting and reducing a large picture: the
whole-picture paths (read_picture, then write_picture; or the whole
codes through ordered_dither / median_cut and write_indexed) against
`portray convert`, `portray dither` and `portray mclut`, which read and
write in bands. Each conversion is its own process; the peak resident
set is the kernel's (wait4).

    python bench/convert_memory.py [SIDE [PATH]]

makes a SIDE x SIDE float32 XYZ EXR at PATH once (default 8192,
/tmp/portray-convert-big.exr) and prints Markdown rows."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

WHOLE = """
import sys
from pathlib import Path
from portray.display import DisplayOptions, load_profile
from portray.pictures import read_picture, write_picture
srgb = load_profile("srgb")
picture = read_picture(Path(sys.argv[1]), srgb)
write_picture(Path(sys.argv[2]), picture, srgb, True, DisplayOptions())
"""
CONVERT = ["-m", "portray", "convert", "-q", "--display", "srgb"]
REDUCE_WHOLE = """
import sys
from pathlib import Path
from portray.display import DisplayOptions, load_profile
from portray.palette import median_cut, ordered_dither, write_indexed
from portray.pictures import device_codes, read_picture
srgb = load_profile("srgb")
codes = device_codes(read_picture(Path(sys.argv[1]), srgb), srgb, DisplayOptions(), bits=8)
image = ordered_dither(codes, srgb) if sys.argv[3] == "dither" else median_cut(codes, 256)
write_indexed(Path(sys.argv[2]), image, run_length=True)
"""


def make_picture(path: Path, side: int) -> None:
    """A gradient with noise, written a band at a time."""
    import numpy as np

    from portray.imageio import XYZ_CHROMATICITIES, image_stream

    rng = np.random.default_rng(0)
    attributes = {"chromaticities": XYZ_CHROMATICITIES}
    with image_stream(path, side, side, 3, np.float32, attributes) as picture:
        for top in range(0, side, 256):
            rows = min(256, side - top)
            ramp = np.linspace(0, 1, rows * side * 3, dtype=np.float32).reshape(rows, side, 3)
            picture.write(ramp + rng.random((rows, side, 3), dtype=np.float32) * 0.2)


def main() -> None:
    side = int(sys.argv[1]) if len(sys.argv) > 1 else 8192
    source = Path(sys.argv[2] if len(sys.argv) > 2 else "/tmp/portray-convert-big.exr")
    if not source.exists():
        make_picture(source, side)
    print("| conversion | output | peak RSS | wall |")
    print("|---|---|---|---|")
    for label, command in (
        ("whole (read_picture + write_picture)", ["-c", WHOLE]),
        ("portray convert (bands)", CONVERT),
    ):
        for name in ("out.png", "out.exr"):
            target = source.with_name(name)
            started = time.perf_counter()
            process = subprocess.Popen([sys.executable, "-B", *command, str(source), str(target)])
            _, status, usage = os.wait4(process.pid, 0)
            seconds = time.perf_counter() - started
            peak = usage.ru_maxrss / 1024
            failed = "" if status == 0 else " (failed)"
            print(f"| {label} | {name} | {peak:.0f} MiB | {seconds:.1f} s{failed} |")
    for method in ("dither", "mclut"):
        for label, command in (
            (f"whole ({method} of the whole codes)", ["-c", REDUCE_WHOLE]),
            (f"portray {method} (bands)", ["-m", "portray", method, "-q", "--rle", "-o"]),
        ):
            whole = command[0] == "-c"
            target = source.with_name(f"reduced-{method}")
            arguments = [str(source), str(target), method] if whole else [str(target), str(source)]
            started = time.perf_counter()
            process = subprocess.Popen([sys.executable, "-B", *command, *arguments])
            _, status, usage = os.wait4(process.pid, 0)
            seconds = time.perf_counter() - started
            failed = "" if status == 0 else " (failed)"
            name = f"{target.name}.idx"
            print(
                f"| {label} | {name} | {usage.ru_maxrss / 1024:.0f} MiB | {seconds:.1f} s{failed} |"
            )


if __name__ == "__main__":
    main()
