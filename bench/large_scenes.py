"""Reading and compiling large scenes: N spheres on a slab, timed as compile, load, plan and render.

For each N, one process each (so that each peak resident set is the
kernel's figure for that step alone, from ``wait4``):

- compile: ``portray.compile_scene(scene, force=True)``, .scn to .csd;
- load: ``portray.compiled_scene(scene)`` with the .csd up to date (the
  freshness check, reading the file and the reader's checks);
- plan: the whole ``portray plan scene.scn`` process, the .csd up to date;
- render: the whole ``portray render scene.scn -o out.exr --size 512x512``
  process, the .csd up to date.

Each step also prints its CPU seconds (user and system, from ``wait4``):
on a shared machine the wall time alone says little.

``--tree NAME=PATH`` (repeatable) names source trees (folders holding a
``portray`` package with its built ``_core``) to measure side by side in
the same run, as ``--tree before=/tmp/base --tree after=.``; without it,
the installed package.

``--format text|binary`` has the compile step write that form of ``.csd``
(trees from before the binary form know only the default, text);
by default each tree's compiler chooses (text up to 100,000 primitives,
binary above, where the tree has the binary form).

Usage::

    python bench/large_scenes.py [--counts 10000,100000,1000000] [--tree NAME=PATH ...]
                                 [--steps compile,load,plan,render] [--size 512]
                                 [--format default|text|binary]
"""

from __future__ import annotations

import argparse
import math
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script

# One timed step in a fresh interpreter: it prints the step's own seconds.
STEP = """
import sys, time
from portray.compiler import compile_scene, compiled_scene
step, scene, form = sys.argv[1], sys.argv[2], sys.argv[3]
started = time.perf_counter()
if step == "compile" and form == "default":
    compile_scene(scene, force=True)
elif step == "compile":
    compile_scene(scene, force=True, form=form)
else:
    compiled_scene(scene)
print(time.perf_counter() - started)
"""


def slab_scene(count: int, seed: int = 21) -> str:
    """`count` spheres on a grid over a slab, each a little jittered and of
    its own radius, so that the .csd's numbers are of every length."""
    rng = random.Random(seed)
    side = math.ceil(math.sqrt(count))
    spacing = 10.0
    half = side * spacing / 2
    lines = [
        f"camera at (0, {half * 0.9:.1f}, {half * 1.6:.1f})",
        "target at (0, 0, 0)",
        "ambient intensity 0.2 white",
        "background dark grayish blue",
        "light beam intensity 0.9 white at (1, 2, 3) toward (0, 0, 0)",
        f"object is dull light gray block at (0, -1, 0) scale ({half:.1f}, 1, {half:.1f})",
    ]
    for index in range(count):
        row, column = divmod(index, side)
        x = (column + 0.5) * spacing - half + rng.uniform(-1, 1)
        z = (row + 0.5) * spacing - half + rng.uniform(-1, 1)
        radius = rng.uniform(1.5, 4.5)
        lines.append(
            f"object is shiny red sphere at ({x:.2f}, {radius:.3f}, {z:.2f}) "
            f"scale ({radius:.3f}, {radius:.3f}, {radius:.3f})"
        )
    return "\n".join(lines) + "\n"


def timed(command: list[str], tree: Path | None) -> tuple[float, float, float, str]:
    """Runs `command`; its wall seconds, its CPU seconds, its peak resident
    set in MB (the kernel's, from wait4) and what it printed."""
    import time

    environment = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    if tree is not None:
        environment["PYTHONPATH"] = str(tree)
    started = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, env=environment, text=True)
    assert process.stdout is not None
    output = process.stdout.read()
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - started
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        raise SystemExit(f"{command} failed ({process.returncode})")
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, output.strip()


def main() -> None:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--counts", default="10000,100000,1000000")
    options.add_argument("--steps", default="compile,load,plan,render")
    options.add_argument("--size", type=int, default=512)
    options.add_argument("--tree", action="append", default=[], metavar="NAME=PATH")
    options.add_argument("--format", default="default", choices=("default", "text", "binary"))
    arguments = options.parse_args()
    trees: list[tuple[str, Path | None]] = [
        (name, Path(path).resolve()) for name, _, path in (t.partition("=") for t in arguments.tree)
    ] or [("installed", None)]
    steps = arguments.steps.split(",")
    print(f"machine: {describe_machine()}")
    print("| N | .csd MB | tree | step | step s | process s | CPU s | peak RSS MB |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for count in (int(text) for text in arguments.counts.split(",")):
            scene = Path(folder) / f"slab{count}.scn"
            scene.write_text(slab_scene(count))
            for name, tree in trees:
                if "compile" not in steps:
                    # Loading times a fresh .csd: written first, untimed.
                    timed(
                        [sys.executable, "-c", STEP, "compile", str(scene), arguments.format], tree
                    )
                for step in steps:
                    if step == "render":
                        command = [
                            sys.executable, "-m", "portray", "render", str(scene),
                            "-o", str(scene.with_suffix(".exr")),
                            "--size", f"{arguments.size}x{arguments.size}", "-q",
                        ]  # fmt: skip
                    elif step == "plan":
                        command = [sys.executable, "-m", "portray", "plan", str(scene)]
                    else:
                        command = [sys.executable, "-c", STEP, step, str(scene), arguments.format]
                    seconds, cpu, peak, printed = timed(command, tree)
                    own = f"{float(printed):.2f}" if step in ("compile", "load") else "-"
                    size = scene.with_suffix(".csd").stat().st_size / 1e6
                    print(
                        f"| {count:,} | {size:.0f} | {name} | {step} | {own} | "
                        f"{seconds:.2f} | {cpu:.2f} | {peak:.0f} |",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
