"""Peak memory and time of ``portray render`` at film sizes: glass8 to EXR
and PNG, in process and on a ``local:2`` cluster.

Each render is a process of its own; its peak resident set is the
kernel's figure from ``wait4`` (the largest of the process and of every
child it waited for: a local cluster's worker processes included), its
CPU time the same call's user and system seconds.

``--tree NAME=PATH`` (repeatable) names source trees (folders holding a
``portray`` package with its built ``_core``) to measure side by side, as
``--tree before=/tmp/before_stream --tree after=.``; without it, the
installed package.

Usage::

    python bench/streamed_pictures.py [--sizes 4096,8192] [--formats exr,png]
                                      [--where process,local:2] [--tree NAME=PATH ...]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "glass8.scn"


def measured(command: list[str], tree: Path | None) -> tuple[float, float, float]:
    """Runs ``command``: its wall seconds, CPU seconds (user and system,
    children included) and peak resident set in MiB, from ``wait4``."""
    environment = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    if tree is not None:
        environment["PYTHONPATH"] = str(tree)
    started = time.perf_counter()
    process = subprocess.Popen(command, env=environment, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - started
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{command} failed ({os.waitstatus_to_exitcode(status)})")
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def main() -> None:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--sizes", default="4096,8192")
    options.add_argument("--formats", default="exr,png")
    options.add_argument("--where", default="process,local:2")
    options.add_argument("--tree", action="append", default=[], metavar="NAME=PATH")
    arguments = options.parse_args()
    trees: list[tuple[str, Path | None]] = [
        (name, Path(path).resolve()) for name, _, path in (t.partition("=") for t in arguments.tree)
    ] or [("installed", None)]
    print(f"machine: {describe_machine()}")
    print("| size | format | where | tree | wall s | CPU s | peak RSS MiB |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for size in (int(text) for text in arguments.sizes.split(",")):
            for suffix in arguments.formats.split(","):
                for where in arguments.where.split(","):
                    for name, tree in trees:
                        output = Path(folder) / f"glass8.{suffix}"
                        command = [
                            sys.executable,
                            "-m",
                            "portray",
                            "render",
                            str(SCENE),
                            "-o",
                            str(output),
                            "--size",
                            f"{size}x{size}",
                            "-q",
                        ]
                        if where != "process":
                            command += ["--scheduler", where]
                        wall, cpu, peak = measured(command, tree)
                        output.unlink()
                        print(
                            f"| {size}² | {suffix.upper()} | {where} | {name} | {wall:.1f} "
                            f"| {cpu:.1f} | {peak:,.0f} |",
                            flush=True,
                        )


if __name__ == "__main__":
    main()
