"""Compile time of large generated scenes.

Generates a scene of N primitives (single primitives with attributes, class
instances, and two-leaf CSG objects, placed with scale and rotation), then
times the whole ``portray compile`` process (start-up included) and, side
by side on a smaller scene, the lark LALR parser the language was first
written with (parsing only, no semantics), and prints the ratio.

Usage::

    python bench/compile_large.py [--primitives 100000] [--lark-primitives 20000] [--repeat 3]
"""

from __future__ import annotations

import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import bench_arguments  # bench/ is on sys.path when run as a script

HERE = Path(__file__).resolve().parent
COLOURS = ["red", "light moderate blue", "dark grayish green", "very light vivid orange", "white"]
SURFACES = ["", "shiny", "smoothest shiniest", "dull rough", "pure shinier smoother"]
SHAPES = ["sphere", "cylinder", "cone", "block"]


def generate_scene(primitives: int, seed: int = 1984) -> str:
    """A scene with exactly `primitives` leaves."""
    rng = random.Random(seed)
    lines = [
        "camera at (0, 2000, 9000)",
        "target at (0, 0, 0)",
        "light beam intensity 0.8 white at (0, 1000, 1000) toward (0, 0, 0)",
        "class trio is sphere at (0, 1, 0) + (cylinder at (0, 0, 0) - cone at (0, 0, 0))",
    ]

    def place() -> str:
        x, y, z = (rng.uniform(-5000, 5000) for _ in range(3))
        sx, sy, sz = (rng.uniform(1, 40) for _ in range(3))
        rx, ry, rz = (rng.uniform(-180, 180) for _ in range(3))
        return (
            f"at ({x:.3f}, {y:.3f}, {z:.3f}) scale ({sx:.3f}, {sy:.3f}, {sz:.3f}) "
            f"rotate ({rx:.2f}, {ry:.2f}, {rz:.2f})"
        )

    def attributes() -> str:
        return f"{rng.choice(SURFACES)} {rng.choice(COLOURS)}".strip()

    left = primitives
    while left > 0:
        kind = rng.random()
        if kind < 0.3 and left >= 3:
            lines.append(f"object is {attributes()} trio {place()}")
            left -= 3
        elif kind < 0.6 and left >= 2:
            a, b = rng.choice(SHAPES), rng.choice(SHAPES)
            operator = rng.choice("+-&")
            lines.append(f"object is {attributes()} {a} {place()} {operator} {b} {place()}")
            left -= 2
        else:
            lines.append(f"object is {attributes()} {rng.choice(SHAPES)} {place()}")
            left -= 1
    return "\n".join(lines) + "\n"


def time_portray_compile(scene: Path, repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        subprocess.run(
            [sys.executable, "-I", "-m", "portray", "compile", "-f", "-q", str(scene)], check=True
        )
        times.append(time.perf_counter() - started)
    return times


def time_lark_parse(text: str, repeat: int) -> list[float] | None:
    try:
        from lark import Lark
    except ImportError:
        return None
    parser = Lark((HERE / "lark_scene.lark").read_text(), parser="lalr", lexer="basic")
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        parser.parse(text)
        times.append(time.perf_counter() - started)
    return times


def main() -> None:
    arguments = bench_arguments(__doc__, primitives=100_000, lark_primitives=20_000, repeat=3)
    with tempfile.TemporaryDirectory() as folder:
        large = Path(folder) / "large.scn"
        large.write_text(generate_scene(arguments.primitives))
        times = time_portray_compile(large, arguments.repeat)
        csd_size = large.with_suffix(".csd").stat().st_size
        print(
            f"portray compile, {arguments.primitives} primitives "
            f"({large.stat().st_size / 1e6:.1f} MB .scn -> {csd_size / 1e6:.1f} MB .csd): "
            f"median {statistics.median(times):.2f} s of {len(times)} (whole process)"
        )

        small_text = generate_scene(arguments.lark_primitives)
        small = Path(folder) / "small.scn"
        small.write_text(small_text)
        portray_small = statistics.median(time_portray_compile(small, arguments.repeat))
        lark_times = time_lark_parse(small_text, max(1, arguments.repeat // 2))
        if lark_times is None:
            print("lark is not installed (pip install '.[bench]'); no side-by-side figure")
            return
        lark_small = statistics.median(lark_times)
        print(
            f"{arguments.lark_primitives} primitives: portray compile {portray_small:.2f} s "
            f"(whole process, parse + resolve + write), lark parse alone {lark_small:.2f} s; "
            f"lark / portray = {lark_small / portray_small:.1f}x"
        )


if __name__ == "__main__":
    main()
