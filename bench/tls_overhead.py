"""What TLS costs a ``local:N`` cluster: the same LocalCluster (worker
processes with one thread each, everything on 127.0.0.1) over TLS with a
certificate made for the run, as portray starts it, against plain TCP,
alternating; the start-up and whole renders at two sizes, every image
checked bit-identical to the in-process one.

Usage: python bench/tls_overhead.py [--scene scenes/glass8.scn] [--workers 2]
       [--runs 3] [--sizes 512,2048]
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time
from pathlib import Path
from typing import Any

from machine import describe_machine  # bench/ is on sys.path when run as a script


def start(workers: int, tls: bool) -> tuple[Any, float]:
    """A started cluster, and the seconds it took (the certificate too)."""
    import distributed

    from portray import distributed as cluster_module

    started = time.perf_counter()
    security = cluster_module._temporary_security() if tls else None
    local = distributed.LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host=cluster_module.LOOPBACK,
        protocol="tls://" if tls else "tcp://",
        security=security,
        scheduler_port=0,
        dashboard_address=f"{cluster_module.LOOPBACK}:0",
        silence_logs=logging.ERROR,
    )
    # Cluster's own constructor always secures a local cluster: for the
    # plain TCP arm, the same object around a cluster started here.
    cluster = cluster_module.Cluster.__new__(cluster_module.Cluster)
    cluster.scheduler, cluster._local = f"local:{workers}", local
    cluster.client = distributed.Client(local, timeout=30)
    return cluster, time.perf_counter() - started


def main() -> None:
    from portray.compiler import compiled_scene
    from portray.rendering import RenderSettings, render_compiled

    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--scene", default=str(Path(__file__).parents[1] / "scenes/glass8.scn"))
    options.add_argument("--workers", type=int, default=2)
    options.add_argument("--runs", type=int, default=3)
    options.add_argument("--sizes", default="512,2048")
    arguments = options.parse_args()
    print(f"machine: {describe_machine()}")
    compiled = compiled_scene(arguments.scene)
    sizes = [int(size) for size in arguments.sizes.split(",")]
    settings = {size: RenderSettings(width=size, height=size) for size in sizes}
    expected = {size: render_compiled(compiled, settings[size]).xyz for size in sizes}
    times: dict[tuple[str, str], list[float]] = {}
    for _ in range(arguments.runs):
        for protocol in ("tcp", "tls"):
            cluster, seconds = start(arguments.workers, protocol == "tls")
            times.setdefault((protocol, "start"), []).append(seconds)
            for size in sizes:
                started = time.perf_counter()
                [result] = cluster.render([(compiled, settings[size])])
                times.setdefault((protocol, f"{size}x{size}"), []).append(
                    time.perf_counter() - started
                )
                assert (result.xyz == expected[size]).all(), "not bit-identical"
            cluster.close()
    print(f"local:{arguments.workers}, median of {arguments.runs}, alternating:")
    for what in ["start", *[f"{size}x{size}" for size in sizes]]:
        tcp, tls = (statistics.median(times[(protocol, what)]) for protocol in ("tcp", "tls"))
        print(f"{what}: tcp {tcp:.3f} s, tls {tls:.3f} s, ratio {tls / tcp:.2f}")


if __name__ == "__main__":
    main()
