"""What rendering on a Dask cluster costs: a LocalCluster of worker
processes against the in-process renderer on the same machine, alternating
runs, at 512 x 512 and 4096 x 4096; and the parts of the overhead that
decide how it scales across machines (cluster start, scene transfer, the
fixed cost of one work unit).

Usage: python bench/distributed_overhead.py [--scene scenes/glass8.scn]
       [--workers 2] [--runs 3] [--big-runs 1] [--unit 128]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from machine import describe_machine  # bench/ is on sys.path when run as a script

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main() -> None:
    from portray.compiler import compiled_scene
    from portray.distributed import Cluster, _render_unit, _Scene, choose_unit, units_of
    from portray.rendering import RenderSettings, render_compiled

    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--scene", default=str(Path(__file__).parents[1] / "scenes/glass8.scn"))
    options.add_argument("--workers", type=int, default=2)
    options.add_argument("--runs", type=int, default=3)
    options.add_argument("--big-runs", type=int, default=1)
    options.add_argument("--unit", type=int, default=None, help="default: portray's choice")
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    compiled = compiled_scene(arguments.scene)
    started = time.perf_counter()
    with Cluster(f"local:{arguments.workers}") as cluster:
        print(
            f"LocalCluster of {arguments.workers} worker processes (one thread each) started in "
            f"{time.perf_counter() - started:.2f} s"
        )
        # Scene transfer: the .csd text scattered to every worker.
        csd = compiled.to_csd()
        started = time.perf_counter()
        for _ in range(5):
            cluster.client.scatter(_Scene("probe", csd, "."), broadcast=True, hash=False)
        transfer = (time.perf_counter() - started) / 5
        print(
            f"scene transfer: {len(csd):,} bytes of .csd to every worker: {transfer * 1e3:.1f} ms"
        )
        # A unit's fixed cost: a 1 x 1 unit, through the scheduler and in place.
        tiny = RenderSettings(width=512, height=512, region=(0, 0, 1, 1), threads=1)
        scene = cluster.client.scatter(_Scene("tiny", csd, "."), broadcast=True, hash=False)
        cluster.client.submit(_render_unit, scene, tiny, pure=False).result()
        started = time.perf_counter()
        futures = [cluster.client.submit(_render_unit, scene, tiny, pure=False) for _ in range(200)]
        cluster.client.gather(futures)
        per_unit = (time.perf_counter() - started) / 200
        started = time.perf_counter()
        for _ in range(50):
            render_compiled(compiled, tiny)
        in_place = (time.perf_counter() - started) / 50
        print(
            f"a 1x1 unit: {per_unit * 1e3:.2f} ms through the cluster (200 queued), of which "
            f"{in_place * 1e3:.2f} ms is the render call itself (spectra, threads; world kept)"
        )
        for size, runs in ((512, arguments.runs), (4096, arguments.big_runs)):
            if runs < 1:
                continue
            settings = RenderSettings(width=size, height=size)
            here: list[float] = []
            there: list[float] = []
            for _ in range(runs):
                started = time.perf_counter()
                local = render_compiled(compiled, settings)
                here.append(time.perf_counter() - started)
                started = time.perf_counter()
                [distributed] = cluster.render([(compiled, settings)], unit=arguments.unit)
                there.append(time.perf_counter() - started)
                assert (local.xyz == distributed.xyz).all(), "not bit-identical"
                del local, distributed
            side = arguments.unit or choose_unit([(size, size)], arguments.workers)
            units = len(units_of(size, size, side))
            a, b = statistics.median(here), statistics.median(there)
            print(
                f"{size}x{size}, {units} units of {side} px, median of {runs}: "
                f"in-process {a:.3f} s, local:{arguments.workers} {b:.3f} s, "
                f"ratio {b / a:.2f} (bit-identical)"
            )


if __name__ == "__main__":
    main()
