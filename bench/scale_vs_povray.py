"""portray against POV-Ray 3.7 at scale, side by side in one run (issue
21's goals): glass8 at a film resolution to EXR and PNG, and spheres on a
slab (a first render that compiles the scene, then a re-render with the
.csd up to date) at 512 x 512. Each run is its own process; CPU seconds
and the peak resident set are the kernel's (wait4). POV-Ray traces with
the issue's settings, `+A0.05 +AM1 +R3 +WT2` (adaptive anti-aliasing on a
3 x 3 grid, two threads), portray with its defaults (the report's
adaptive 3 x 3 supersampling, both cores).

    python bench/scale_vs_povray.py [--size 4096] [--spheres 1000000]
        [--baseline ROOT] [--repeat 1] [--no-png]

prints a Markdown table with the ratios. ``--spheres 0`` leaves the slab
out; ``--baseline ROOT`` renders glass8 with the ``portray`` of another
checkout too (ROOT first on the children's ``PYTHONPATH``: its package and
its built ``_core``), alternating with this one's, ``--repeat`` times: the
before and after of a change on one machine under the same load."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
GLASS8 = HERE.parent / "scenes" / "glass8.scn"
GLASS8_POV = HERE / "povray" / "glass8.pov"
POVRAY_FLAGS = ("+A0.05", "+AM1", "+R3", "+WT2")


def timed(command: list[str], root: Path | None = None) -> tuple[float, float, float]:
    """Wall seconds, CPU seconds and peak MiB of one process (with ``root``
    first on its ``PYTHONPATH``, if given)."""
    environment = dict(os.environ)
    if root is not None:
        environment["PYTHONPATH"] = os.pathsep.join(
            [str(root), *filter(None, [environment.get("PYTHONPATH")])]
        )
    started = time.perf_counter()
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=environment
    )
    assert process.stderr is not None
    errors = process.stderr.read()
    _, status, usage = os.wait4(process.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{command[0]} failed: {errors.decode(errors='replace')[-400:]}")
    return time.perf_counter() - started, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def portray(scene: Path, size: int, output: Path) -> list[str]:
    return [sys.executable, "-B", "-m", "portray", "render", str(scene), "-o", str(output),
            "--size", f"{size}x{size}", "-q"]  # fmt: skip


def povray(scene: Path, size: int, output: Path) -> list[str]:
    return ["povray", f"+I{scene}", f"+O{output}", "+FN", f"+W{size}", f"+H{size}",
            "-D", "-V", *POVRAY_FLAGS]  # fmt: skip


def in_child(script: str, *arguments: object) -> None:
    """Runs ``script`` in a Python process of its own (bench/ on its path):
    a parent grown by a million-object scene would pass its size to every
    child it forks, and wait4's peak would count it."""
    prelude = "import sys; from pathlib import Path; sys.path.insert(0, sys.argv[1]); "
    command = [sys.executable, "-B", "-c", prelude + script, str(HERE), *map(str, arguments)]
    subprocess.run(command, check=True)


def write_slab(scene: Path, count: int) -> None:
    """The slab scene (bench/large_scenes.py) written by a child."""
    script = "from large_scenes import slab_scene; "
    in_child(script + "Path(sys.argv[2]).write_text(slab_scene(int(sys.argv[3])))", scene, count)


def slab_pov(scene: Path, pov: Path) -> None:
    """The slab scene in POV-Ray's language, through the scene converter."""
    script = "from pov_scene import pov_text; from portray.compiler import compiled_scene; "
    in_child(
        script
        + "Path(sys.argv[3]).write_text(pov_text(compiled_scene(Path(sys.argv[2])).to_dict()))",
        scene,
        pov,
    )


def row(label: str, ours: tuple[float, float, float], theirs: tuple[float, float, float]) -> str:
    wall, cpu, peak = ours
    pov_wall, pov_cpu, pov_peak = theirs
    return (
        f"| {label} | {wall:.1f} / {cpu:.1f} / {peak:,.0f} | {pov_wall:.1f} / {pov_cpu:.1f} / "
        f"{pov_peak:,.0f} | {pov_cpu / cpu:.1f}x | {pov_wall / wall:.1f}x |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=4096)
    parser.add_argument("--spheres", type=int, default=1_000_000)
    parser.add_argument("--baseline", type=Path, default=None)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--no-png", action="store_true")
    arguments = parser.parse_args()
    print(
        "| work | portray: wall s / CPU s / peak MiB | POV-Ray 3.7: wall s / CPU s / peak MiB "
        "| CPU ratio (POV-Ray / portray) | wall ratio |"
    )
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        size = arguments.size
        subprocess.run(portray(GLASS8, 64, folder / "warm.png"), check=True)
        theirs = timed(povray(GLASS8_POV, size, folder / "pov.png"))
        sides: list[tuple[str, Path | None]] = [("", None)]
        if arguments.baseline is not None:
            sides = [(" (baseline)", arguments.baseline.resolve()), (" (this checkout)", None)]
        for _ in range(arguments.repeat):
            for suffix in ("exr",) if arguments.no_png else ("exr", "png"):
                for label, root in sides:
                    ours = timed(portray(GLASS8, size, folder / f"glass8.{suffix}"), root)
                    print(row(f"glass8 {size}² to {suffix.upper()}{label}", ours, theirs))
        count = arguments.spheres
        if count == 0:
            return
        scene = folder / f"slab{count}.scn"
        write_slab(scene, count)
        pov = folder / f"slab{count}.pov"
        slab_pov(scene, pov)
        scene.with_suffix(".csd").unlink()
        theirs = timed(povray(pov, 512, folder / "slab-pov.png"))
        first = timed(portray(scene, 512, folder / "slab-first.png"))
        again = timed(portray(scene, 512, folder / "slab-again.png"))
        print(row(f"{count:,} spheres, 512², compile + render", first, theirs))
        print(row(f"{count:,} spheres, 512², render (.csd up to date)", again, theirs))


if __name__ == "__main__":
    main()
