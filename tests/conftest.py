"""Shared fixtures: paths to the shipped scenes and a helper to compile text."""

from __future__ import annotations

from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parent.parent
SCENES = REPOSITORY / "scenes"


@pytest.fixture
def scenes() -> Path:
    return SCENES
