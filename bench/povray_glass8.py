"""portray against POV-Ray 3.7 on glass8, alternating runs, 512 x 512.

Both use adaptive anti-aliasing with a 3 x 3 grid (portray's default, the
report's; POV-Ray +AM1 +R3) and a trace depth of 10 with a 1/512 bailout.
Prints the medians and their ratios: render time (POV-Ray's "Trace Time",
portray's own render timer) and whole-process wall time (start-up, parsing
or compiling, rendering and writing the PNG).

Usage: python bench/povray_glass8.py [--runs 5] [--size 512]
"""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path

from common import bench_arguments  # bench/ is on sys.path when run as a script
from povray_scenes import run_portray, run_povray

HERE = Path(__file__).resolve().parent
SCENE = HERE.parent / "scenes" / "glass8.scn"
POV_SCENE = HERE / "povray" / "glass8.pov"


def main() -> None:
    arguments = bench_arguments(__doc__, needs_povray=True, runs=5, size=512)
    portray_runs: list[tuple[float, float]] = []
    povray_runs: list[tuple[float, float]] = []
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        mine, theirs = folder / "portray.png", folder / "povray.png"
        run_portray(SCENE, arguments.size, mine)  # compile the .csd and warm the caches once
        run_povray(POV_SCENE, arguments.size, theirs)
        for _ in range(arguments.runs):
            portray_runs.append(run_portray(SCENE, arguments.size, mine))
            povray_runs.append(run_povray(POV_SCENE, arguments.size, theirs))

    def median(runs: list[tuple[float, float]], k: int) -> float:
        return statistics.median(run[k] for run in runs)

    size, count = arguments.size, arguments.runs
    print(f"glass8 {size}x{size}, {count} alternating runs each, medians:")
    for k, label in [(0, "render time:  "), (1, "whole process:")]:
        mine, theirs = median(portray_runs, k), median(povray_runs, k)
        print(
            f"  {label} portray {mine:.3f} s   POV-Ray {theirs:.3f} s   "
            f"portray / POV-Ray = {mine / theirs:.3f}"
        )


if __name__ == "__main__":
    main()
