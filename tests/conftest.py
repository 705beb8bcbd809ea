"""Shared fixtures: the shipped scenes and a runner for the command line."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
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
