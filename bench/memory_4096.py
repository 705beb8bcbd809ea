"""Peak resident memory of a film-recorder resolution render: `portray
render` at 4096 x 4096 to a float XYZ .exr and to an 8-bit .png, each in a
fresh process (its peak, from the kernel's own count). Target: under 1 GiB.

Usage: python bench/memory_4096.py [--scene scenes/glass8.scn] [--size 4096]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script


def peak_of(command: list[str]) -> tuple[float, float]:
    """Runs ``command`` alone in a child process: (peak MiB, seconds)."""
    # The children's peak is the largest of any child so far: measure each
    # in a child of its own.
    probe = (
        "import resource, subprocess, sys, time; started = time.perf_counter(); "
        "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, "
        "time.perf_counter() - started)"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe, *command], check=True, capture_output=True, text=True
    )
    kilobytes, seconds = result.stdout.split()
    return int(kilobytes) / 1024, float(seconds)


def main() -> None:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--scene", default=str(Path(__file__).parents[1] / "scenes/glass8.scn"))
    options.add_argument("--size", type=int, default=4096)
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    with tempfile.TemporaryDirectory() as folder:
        for suffix in (".exr", ".png"):
            output = Path(folder) / f"big{suffix}"
            command = [
                sys.executable,
                "-m",
                "portray",
                "render",
                arguments.scene,
                "-o",
                str(output),
                "--size",
                f"{arguments.size}x{arguments.size}",
                "-q",
            ]
            peak, seconds = peak_of(command)
            verdict = "under" if peak < 1024 else "OVER"
            print(
                f"{arguments.size}x{arguments.size} to {suffix}: peak resident {peak:.0f} MiB "
                f"({verdict} 1 GiB), {seconds:.1f} s"
            )


if __name__ == "__main__":
    main()
