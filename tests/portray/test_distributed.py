"""Rendering on a Dask cluster: work units put back bit-identically, one
frame or a roll of several, a worker killed mid-render, and a scheduler
that is not there or goes away."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from portray.compiler import compiled_scene
from portray.distributed import Cluster, ClusterError, parse_scheduler, units_of
from portray.errors import PortrayError
from portray.rendering import RenderSettings, render_compiled

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_scheduler_addresses() -> None:
    assert parse_scheduler("local") == ("local", 0)
    assert parse_scheduler("local:3") == ("local", 3)
    assert parse_scheduler("tcp://example.org:8786") == ("tcp://example.org:8786", 0)
    with pytest.raises(PortrayError, match="at least one worker"):
        parse_scheduler("local:0")
    with pytest.raises(PortrayError, match="expected a scheduler address"):
        parse_scheduler("nowhere")


def test_units_cover_the_frame_once() -> None:
    units = units_of(300, 200, 128)
    covered = np.zeros((200, 300), dtype=int)
    for x, y, width, height in units:
        covered[y : y + height, x : x + width] += 1
    assert (covered == 1).all() and len(units) == 6


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    with Cluster("local:2") as started:
        yield started


def test_glass8_is_bit_identical_to_the_local_render(cluster: Cluster) -> None:
    compiled = compiled_scene(SCENES / "glass8.scn")
    settings = RenderSettings(width=256, height=192)
    local = render_compiled(compiled, settings)
    seen: list[tuple[int, int]] = []
    [distributed] = cluster.render(
        [(compiled, settings)], progress=lambda d, t: seen.append((d, t)), unit=64
    )
    assert np.array_equal(distributed.xyz, local.xyz)
    # Each unit traces the pixel corners on its own border: those the units
    # share, twice (with what they lead to); nothing else differs.
    twice = sum((w + 1) * (h + 1) for _, _, w, h in units_of(256, 192, 64)) - 257 * 193
    assert distributed.counters["primary_rays"] == local.counters["primary_rays"] + twice
    assert all(distributed.counters[k] >= local.counters[k] for k in local.counters)
    assert distributed.counters["refined_pixels"] == local.counters["refined_pixels"]
    assert np.array_equal(distributed.white, local.white)
    assert seen[-1] == (12, 12) and [d for d, _ in seen] == list(range(1, 13))
    assert cluster.workers == 2


def test_a_roll_of_frames_is_bit_identical(cluster: Cluster) -> None:
    settings = RenderSettings(width=160, height=120)
    frames = [
        (compiled_scene(SCENES / name), settings)
        for name in ("glass8.scn", "spotlit.scn", "everything.scn", "glass8.scn")
    ]
    results = cluster.render(frames, unit=48)
    for (compiled, _), result in zip(frames, results, strict=True):
        assert np.array_equal(result.xyz, render_compiled(compiled, settings).xyz)


def test_a_worker_killed_mid_render_loses_only_its_units(cluster: Cluster) -> None:
    compiled = compiled_scene(SCENES / "glass8.scn")
    settings = RenderSettings(width=512, height=512)
    victim = min(cluster.client.run(os.getpid).values())

    def progress(done: int, total: int) -> None:
        if done == 3:
            os.kill(victim, signal.SIGKILL)

    [result] = cluster.render([(compiled, settings)], progress=progress, unit=64)
    assert np.array_equal(result.xyz, render_compiled(compiled, settings).xyz)
    # The nanny started a new worker in its place.
    assert victim not in cluster.client.run(os.getpid).values()


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def test_a_scheduler_that_goes_away_stops_the_render_with_a_clear_error(tmp_path: Path) -> None:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    # Isolated and away from the checkout, whose portray/ folder (no
    # compiled core) must not shadow the installed package.
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    scheduler = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--port",
            str(port),
            "--dashboard-address",
            ":0",
        ],
        **quiet,  # type: ignore[call-overload]
    )
    worker = subprocess.Popen(
        [sys.executable, "-I", "-m", "distributed.cli.dask_worker", address, "--nthreads", "1"],
        **quiet,  # type: ignore[call-overload]
    )
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                cluster = Cluster(address, timeout=5)
            except ClusterError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
                continue
            if cluster.workers:
                break
            cluster.close()
            time.sleep(0.5)
        compiled = compiled_scene(SCENES / "glass8.scn")

        def progress(done: int, total: int) -> None:
            if done == 2:
                scheduler.kill()

        with cluster, pytest.raises(ClusterError, match=r"stopped after 2 of 64 units"):
            cluster.render([(compiled, RenderSettings(width=512, height=512))], progress, 64)
    finally:
        scheduler.kill()
        worker.kill()
        scheduler.wait()
        worker.wait()


def test_the_command_line_renders_on_a_local_cluster(tmp_path: Path, cli: Cli) -> None:
    from portray.imageio import read_image

    here, there = tmp_path / "here.exr", tmp_path / "there.exr"
    for output, extra in ((here, ()), (there, ("--scheduler", "local:2", "--unit", "96"))):
        result = cli(
            "render", str(SCENES / "glass8.scn"), "-o", str(output), "--size", "200x150", *extra
        )
        assert result.returncode == 0, result.stderr
        # On a cluster, one line says which and how big; in process, nothing.
        said = result.stderr.splitlines()
        if extra:
            assert len(said) == 1, said
            assert re.fullmatch(
                r"Dask scheduler tls://127\.0\.0\.1:\d+ \(local\): 2 workers, 2 threads; "
                r".*dashboard.*",
                said[0],
            ), said
        else:
            assert said == []
    assert np.array_equal(read_image(here)[0], read_image(there)[0])
    quiet = cli(
        "render",
        str(SCENES / "glass8.scn"),
        "-o",
        str(there),
        "--size",
        "8x8",
        "-q",
        "--scheduler",
        "local:1",
    )
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr


def test_an_unreachable_scheduler_is_a_clear_error(
    tmp_path: Path, cli: Cli, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "1s")
    address = f"tcp://127.0.0.1:{_free_port()}"
    output = tmp_path / "never.exr"
    result = cli("render", str(SCENES / "glass8.scn"), "-o", str(output), "--scheduler", address)
    assert result.returncode == 1
    assert f"cannot reach the Dask scheduler at {address}" in result.stderr
    assert "Traceback" not in result.stderr and not output.exists()
    roll = tmp_path / "roll"
    shot = cli(
        "shoot",
        str(SCENES / "glass8.scn"),
        "--roll",
        str(roll),
        "--scheduler",
        address,
        "--sim-speed",
        "1e9",
    )
    assert shot.returncode == 1 and "cannot reach the Dask scheduler" in shot.stderr
    # Nothing was exposed: the roll folder never appeared.
    assert not roll.exists()


def test_the_unit_gives_every_worker_four() -> None:
    from portray.distributed import choose_unit

    assert choose_unit([(512, 512)], 2) == 128  # 16 units; 256 would give 4
    assert choose_unit([(4096, 4096)], 2) == 512
    assert choose_unit([(512, 512)] * 36, 16) == 256  # a roll: 144 units
    assert choose_unit([(64, 64)], 8) == 64
