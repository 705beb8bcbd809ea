"""Shared fixtures: the shipped scenes, a runner for the command line, and
``portray sim serve`` run for a test."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parent.parent
SCENES = REPOSITORY / "scenes"

Cli = Callable[..., subprocess.CompletedProcess[str]]


def run_portray(*arguments: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Runs ``portray ARGUMENTS`` in a new interpreter and captures it."""
    return subprocess.run(
        # Isolated mode (-I): the checkout's own portray/ folder, which has no
        # compiled extension, must not shadow the installed package.
        [sys.executable, "-I", "-m", "portray", *arguments],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture
def scenes() -> Path:
    return SCENES


@pytest.fixture
def cli() -> Cli:
    return run_portray


@dataclass
class Served:
    """A running ``portray sim serve``: each served device's port by name,
    the process, and (once it is stopped) what it said on standard error."""

    pid: int
    ports: dict[str, str] = field(default_factory=dict)
    errors: str = ""


SimServe = Callable[..., AbstractContextManager[Served]]


@contextmanager
def _sim_serve(*arguments: str) -> Iterator[Served]:
    """Runs ``portray sim serve ARGUMENTS`` until every device it serves has
    said where; afterwards stops it with SIGTERM and checks it ended well."""
    process = subprocess.Popen(
        [sys.executable, "-I", "-m", "portray", "sim", "serve", *arguments],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    served = Served(process.pid)
    try:
        assert process.stdout is not None
        expected = 2 if "--framebuffer" in arguments else 1
        while len(served.ports) < expected:
            line = process.stdout.readline()
            assert " simulator on /dev/" in line, line + process.communicate(timeout=10)[1]
            name, _, _, port = line.split()
            served.ports[name] = port
        yield served
    finally:
        os.kill(process.pid, signal.SIGTERM)
        _, served.errors = process.communicate(timeout=20)
    assert process.returncode == 0, served.errors
    assert "Traceback" not in served.errors, served.errors


@pytest.fixture
def sim_serve() -> SimServe:
    return _sim_serve
