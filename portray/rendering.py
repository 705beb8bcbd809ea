"""Rendering a scene to a CIE XYZ image.

The core (Rust) traces rays; this module makes the spectral inputs from the
scene's colours (:mod:`portray.spectral`), passes the settings, and wraps
the result as a numpy array.

Examples
--------
>>> import portray
>>> result = portray.render_text(
...     "camera at (0, 0, 10) object is white sphere at (0, 0, 0)",
...     settings=portray.RenderSettings(width=8, height=8, aa_threshold=None),
... )
>>> result.xyz.shape, result.xyz.dtype.name
((8, 8, 3), 'float32')
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from portray import _core
from portray.compiler import compiled_scene
from portray.plan import planned_settings

# RenderSettings is defined in portray.settings (the plan takes it too) and
# imported from here as well.
from portray.settings import DEFAULT_AA_THRESHOLD, MAX_AA_DEPTH, RenderSettings
from portray.spectral import SpectralBands


@dataclass(frozen=True)
class RenderResult:
    xyz: np.ndarray
    """``(height, width, 3)`` float32 CIE XYZ; a flat spectrum of 1 has Y = 1."""
    white: np.ndarray
    """XYZ of the scene white (a flat spectrum of 1: illuminant E)."""
    counters: dict[str, int]
    settings: RenderSettings
    seconds: float


def render_compiled(
    compiled: _core.CompiledScene,
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> RenderResult:
    """Renders a compiled scene; releases the interpreter lock meanwhile."""
    settings = planned_settings(compiled, settings or RenderSettings())
    bands = SpectralBands(settings.bands)
    colors = compiled.colors()

    def spectrum(rgb: tuple[float, float, float]) -> list[float]:
        return [float(v) for v in np.clip(bands.spectrum_of_rgb(rgb), 0.0, None)]

    started = time.perf_counter()
    data, counters = _core.render(
        compiled,
        xyz_weights=[list(map(float, row)) for row in bands.xyz_weights],
        materials=[spectrum(rgb) for rgb in colors["materials"]],
        lights=[spectrum(rgb) for rgb in colors["lights"]],
        ambient=spectrum(colors["ambient"]),
        background=spectrum(colors["background"]),
        settings=settings,
        progress=progress,
    )
    seconds = time.perf_counter() - started
    _, _, width, height = settings.region or (0, 0, settings.width, settings.height)
    # The bytearray is the array's own writable memory: no copy.
    xyz = np.frombuffer(data, dtype=np.float32).reshape(height, width, 3)
    return RenderResult(xyz, bands.white_xyz, counters, settings, seconds)


def render(
    path: str | os.PathLike[str],
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> RenderResult:
    """Renders a ``.scn`` (compiled first if its ``.csd`` is stale) or a ``.csd``."""
    return render_compiled(compiled_scene(path), settings, progress)


def render_text(
    text: str, settings: RenderSettings | None = None, **kwargs: object
) -> RenderResult:
    """Renders scene description text (nothing is written)."""
    compiled = _core.compile_text(text, "<string>", os.fspath(Path(".").resolve()))
    return render_compiled(compiled, settings, **kwargs)  # type: ignore[arg-type]


__all__ = [
    "DEFAULT_AA_THRESHOLD",
    "MAX_AA_DEPTH",
    "RenderResult",
    "RenderSettings",
    "render",
    "render_compiled",
    "render_text",
]
