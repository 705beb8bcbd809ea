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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from portray import _core
from portray.errors import SettingsError
from portray.spectral import BandLayout, SampleLayout, SpectralBands

DEFAULT_AA_THRESHOLD = 0.04
MAX_AA_DEPTH = 6
"""The most levels of supersampling refinement (the core's limit: 4**6
sub-pixels a pixel at most)."""
"""Refine a pixel when a corner's X, Y or Z differs from the mean by more."""


@dataclass(frozen=True)
class RenderSettings:
    """What a render is asked to do (report 6.2.2 and the conventions)."""

    width: int = 512
    height: int = 512
    bands: BandLayout | SampleLayout = field(default_factory=SampleLayout.optimised)
    """How spectra are sampled: by default the 6-sample optimised rule; the
    report's eight 50 nm bands are ``BandLayout.equal(8)``."""
    aa_threshold: float | None = DEFAULT_AA_THRESHOLD
    """``None`` turns adaptive supersampling off (one ray per pixel centre)."""
    aa_depth: int = 1
    """Levels of refinement; 1 is the report's 3 x 3 grid."""
    max_depth: int = 10
    depth_threshold: float = 1 / 512
    """Adaptive depth control: secondary rays that could contribute less
    than this to the pixel are not traced."""
    threads: int = 0
    """0: one per core."""
    tile_size: int = 32
    plan: bool = True
    """Apply the render plan's whole-scene decisions (portray.plan): one
    spectral band when every spectrum is flat."""
    region: tuple[int, int, int, int] | None = None
    """Only this part of the image, ``(x, y, width, height)`` in pixels from
    the top left (a distributed render's work unit); every pixel comes out
    exactly as in the whole image."""
    without: tuple[str, ...] = ()
    """Work-saving shortcuts of the core not to take (names in
    ``portray._core.SHORTCUTS``; ``portray render --without``): the work they
    leave out is done after all, so that benchmarks can time each one."""

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise SettingsError(
                f"the image size must be at least 1 x 1, not {self.width} x {self.height}"
            )
        if self.bands.count > _core.MAX_BANDS:
            raise SettingsError(f"at most {_core.MAX_BANDS} bands, not {self.bands.count}")
        if self.aa_threshold is not None and not self.aa_threshold >= 0:
            raise SettingsError(
                f"the anti-aliasing threshold must be >= 0, not {self.aa_threshold}"
            )
        if not 1 <= self.aa_depth <= MAX_AA_DEPTH:
            raise SettingsError(
                f"the anti-aliasing depth must be 1 to {MAX_AA_DEPTH}, not {self.aa_depth}"
            )
        if not 0 <= self.max_depth <= _core.MAX_DEPTH:
            raise SettingsError(
                f"the depth limit must be 0 to {_core.MAX_DEPTH}, not {self.max_depth}"
            )
        if not 0 <= self.threads <= _core.MAX_THREADS:
            raise SettingsError(
                f"the thread count must be 0 to {_core.MAX_THREADS}, not {self.threads}"
            )
        if self.tile_size < 1:
            raise SettingsError(f"the tile size must be >= 1, not {self.tile_size}")
        unknown = [name for name in self.without if name not in _core.SHORTCUTS]
        if unknown:
            raise SettingsError(
                f"no shortcut is called {unknown[0]!r}; the shortcuts are "
                + ", ".join(_core.SHORTCUTS)
            )
        if self.region is not None:
            x, y, width, height = self.region
            if not (0 <= x < x + width <= self.width and 0 <= y < y + height <= self.height):
                raise SettingsError(
                    f"the region {width}x{height} at ({x}, {y}) is not inside the "
                    f"{self.width}x{self.height} image"
                )

    def describe(self) -> str:
        aa = (
            "off"
            if self.aa_threshold is None
            else f"threshold {self.aa_threshold:g}, depth {self.aa_depth}"
        )
        return (
            f"{self.width}x{self.height}, {self.bands.describe()}, anti-aliasing {aa}, "
            f"depth limit {self.max_depth}, depth threshold {self.depth_threshold:g}"
            + (f", without {', '.join(self.without)}" if self.without else "")
        )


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
        width=settings.width,
        height=settings.height,
        aa_threshold=settings.aa_threshold,
        aa_depth=settings.aa_depth,
        max_depth=settings.max_depth,
        depth_threshold=settings.depth_threshold,
        threads=settings.threads,
        tile_size=settings.tile_size,
        region=settings.region,
        without=list(settings.without),
        progress=progress,
    )
    seconds = time.perf_counter() - started
    _, _, width, height = settings.region or (0, 0, settings.width, settings.height)
    # The bytearray is the array's own writable memory: no copy.
    xyz = np.frombuffer(data, dtype=np.float32).reshape(height, width, 3)
    return RenderResult(xyz, bands.white_xyz, counters, settings, seconds)


def planned_settings(compiled: _core.CompiledScene, settings: RenderSettings) -> RenderSettings:
    """The settings a render uses: with ``settings.plan``, the spectral
    layout the plan chooses (portray.plan): one band when every colour of
    the scene is grey (flat spectra: any layout gives the same picture, to
    rounding), and a shipped rule of fewer samples than the one asked for
    when its error for this scene's colours is proven within
    ``portray.spectral_bound.FEWER_SAMPLES_BOUND`` of white."""
    bands, _ = planned_bands(compiled.colors(), settings) if settings.plan else (None, None)
    if bands is None or bands == settings.bands:
        return settings
    from dataclasses import replace

    return replace(settings, bands=bands, plan=False)


def all_grey(colors: dict[str, Any]) -> bool:
    """Whether every colour of a scene (``compiled.colors()``: materials,
    lights, ambient, background) is grey, so that every spectrum is flat."""
    everything = [*colors["materials"], *colors["lights"], colors["ambient"], colors["background"]]
    return all(r == g == b for r, g, b in everything)


def planned_bands(
    colors: dict[str, Any], settings: RenderSettings, *, bound_kept: bool = False
) -> tuple[BandLayout | SampleLayout, float | None]:
    """The plan's spectral layout for a scene of these colours, and the
    bound of its spectral error relative to white (0 for one band of a grey
    scene; ``None`` when not worked out: equal bands, too many colours, or a
    rule kept without ``bound_kept``)."""
    if settings.bands.count == 1:
        return settings.bands, None
    if all_grey(colors):
        return BandLayout.equal(1), 0.0
    from portray.spectral import SAMPLE_COUNTS

    shipped = [SampleLayout.optimised(count) for count in SAMPLE_COUNTS]
    if not isinstance(settings.bands, SampleLayout) or settings.bands not in shipped:
        return settings.bands, None
    from portray.spectral_bound import fewest_samples

    return fewest_samples(colors, settings.bands, bound_kept=bound_kept)


def render(
    path: str | os.PathLike[str],
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> RenderResult:
    """Renders a ``.scn`` (compiled first if its ``.csd`` is stale) or a ``.csd``."""
    return render_compiled(load_compiled(path), settings, progress)


def load_compiled(path: str | os.PathLike[str]) -> _core.CompiledScene:
    """The compiled scene of a ``.scn`` (compiled first if its ``.csd`` is
    stale) or a ``.csd``."""
    from portray.compiler import compile_scene
    from portray.scene.loader import compiled_from_csd

    path = Path(path)
    if path.suffix.lower() == ".csd":
        return compiled_from_csd(path)
    compiled = compile_scene(path)
    return compiled.scene if compiled.scene is not None else compiled_from_csd(compiled.csd)


def render_text(
    text: str, settings: RenderSettings | None = None, **kwargs: object
) -> RenderResult:
    """Renders scene description text (nothing is written)."""
    compiled = _core.compile_text(text, "<string>", os.fspath(Path(".").resolve()))
    return render_compiled(compiled, settings, **kwargs)  # type: ignore[arg-type]


__all__ = ["RenderResult", "RenderSettings", "render", "render_compiled", "render_text"]
