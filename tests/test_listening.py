"""Every server portray starts listens on the loopback address only: the
local cluster of a ``--scheduler local:2`` render (scheduler, dashboard,
nannies, workers) and the simulators of ``portray sim serve``. Each
command runs in its own interpreter; the listening sockets of it and all
its children are read while it works."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import psutil
import pytest

if TYPE_CHECKING:
    from conftest import SimServe

SCENES = Path(__file__).resolve().parent.parent / "scenes"
LOOPBACK = {"127.0.0.1", "::1"}


def listening(pid: int) -> dict[int, set[tuple[str, int]]]:
    """The addresses that process ``pid`` and its children listen on (TCP),
    or are bound to with no peer (UDP), by process."""
    found: dict[int, set[tuple[str, int]]] = {}
    try:
        processes = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return found
    for process in processes:
        try:
            connections = process.net_connections(kind="inet")
        except (psutil.NoSuchProcess, psutil.ZombieProcess):
            continue
        for connection in connections:
            tcp_server = connection.status == psutil.CONN_LISTEN
            udp_bound = (
                connection.type == socket.SOCK_DGRAM and connection.laddr and not connection.raddr
            )
            if tcp_server or udp_bound:
                found.setdefault(process.pid, set()).add(tuple(connection.laddr)[:2])
    return found


def _not_loopback(seen: dict[int, set[tuple[str, int]]]) -> list[tuple[int, str, int]]:
    return [
        (pid, host, port)
        for pid, addresses in seen.items()
        for host, port in addresses
        if host not in LOOPBACK
    ]


def _merge(into: dict[int, set[tuple[str, int]]], seen: dict[int, set[tuple[str, int]]]) -> None:
    for pid, addresses in seen.items():
        into.setdefault(pid, set()).update(addresses)


def test_a_local_cluster_render_listens_on_loopback_only(tmp_path: Path) -> None:
    said = tmp_path / "stderr.txt"
    output = tmp_path / "glass8.exr"
    scene = str(SCENES / "glass8.scn")
    arguments = [
        "render",
        scene,
        "-o",
        str(output),
        "--size",
        "1024x1024",
        "--scheduler",
        "local:2",
    ]
    with said.open("w") as errors:
        render = subprocess.Popen(
            [sys.executable, "-I", "-m", "portray", *arguments],
            stdout=subprocess.DEVNULL,
            stderr=errors,
            cwd=tmp_path,
        )
    seen: dict[int, set[tuple[str, int]]] = {}
    while_up = 0
    try:
        # Read while the cluster is up: from its description (said once
        # every worker has joined) to the end of the render.
        while render.poll() is None:
            now = listening(render.pid)
            if said.read_text().startswith("Dask scheduler"):
                _merge(seen, now)
                # The scheduler's process and both workers' serve.
                while_up += len(now) >= 3
            time.sleep(0.02)
    finally:
        render.kill()
        render.wait(timeout=60)
    assert render.returncode == 0, said.read_text()
    assert output.exists()
    assert while_up, f"no reading while the cluster was up: {seen}"
    assert sum(len(addresses) for addresses in seen.values()) >= 4, seen
    assert not _not_loopback(seen), seen


@pytest.mark.parametrize("arguments", [["fb8"], ["matrix3000", "--framebuffer", "fb8"]])
def test_served_simulators_listen_on_loopback_only(
    arguments: list[str], sim_serve: SimServe
) -> None:
    # Up once every device it serves has said where.
    with sim_serve(*arguments) as served:
        seen = listening(served.pid)
    assert not _not_loopback(seen), seen
