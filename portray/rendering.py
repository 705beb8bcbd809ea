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
import queue
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Protocol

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
    inputs = _SpectralInputs(compiled, settings)
    started = time.perf_counter()
    xyz, counters = inputs.render(settings, progress)
    seconds = time.perf_counter() - started
    return RenderResult(xyz, inputs.white, counters, settings, seconds)


class _SpectralInputs:
    """The spectra a render of one scene with one band layout takes, made
    once for every region of it that is rendered."""

    def __init__(self, compiled: _core.CompiledScene, settings: RenderSettings) -> None:
        bands = SpectralBands(settings.bands)
        colors = compiled.colors()

        def spectrum(rgb: tuple[float, float, float]) -> list[float]:
            return [float(v) for v in np.clip(bands.spectrum_of_rgb(rgb), 0.0, None)]

        self.compiled = compiled
        self.white: np.ndarray = bands.white_xyz
        self.arguments = {
            "xyz_weights": [list(map(float, row)) for row in bands.xyz_weights],
            "materials": [spectrum(rgb) for rgb in colors["materials"]],
            "lights": [spectrum(rgb) for rgb in colors["lights"]],
            "ambient": spectrum(colors["ambient"]),
            "background": spectrum(colors["background"]),
        }

    def render(
        self, settings: RenderSettings, progress: Callable[[int, int], object] | None
    ) -> tuple[np.ndarray, dict[str, int]]:
        """The ``(height, width, 3)`` XYZ of ``settings``' region (or frame)."""
        data, counters = _core.render(
            self.compiled,
            **self.arguments,  # type: ignore[arg-type]
            settings=settings,
            progress=progress,
        )
        _, _, width, height = settings.region or (0, 0, settings.width, settings.height)
        # The bytearray is the array's own writable memory: no copy.
        xyz = np.frombuffer(data, dtype=np.float32).reshape(height, width, 3)
        return xyz, counters


class StreamedRender(Protocol):
    """A render that gives its picture in bands of rows from the top, as
    it renders them (:class:`BandedRender` in process,
    :meth:`portray.distributed.Cluster.render_bands` on a cluster); its
    work and time are known after the last band."""

    width: int
    height: int
    white: np.ndarray
    counters: dict[str, int]
    seconds: float

    def __iter__(self) -> Iterator[np.ndarray]: ...


BAND_PIXELS = 1 << 19
"""About the pixels of a band of a streamed render (:class:`BandedRender`):
6 MiB of float32 XYZ, and its display conversion's float64 steps a few
times that, whatever the picture's size. A band costs about 4 ms beyond
its tracing (its camera buffer, the render's start): at 8192 pixels wide,
128 bands of 64 rows."""


def band_rows(width: int, tile_size: int, pixels: int = BAND_PIXELS) -> int:
    """The rows of a band ``width`` pixels wide: about ``pixels`` pixels, a
    whole number of tiles high where that is at least one tile (then each
    band's tiles are the whole frame's, and only the pixel corners on the
    rows between bands are traced twice).

    Examples
    --------
    >>> band_rows(8192, 32), band_rows(100, 32), band_rows(100_000, 32)
    (64, 5216, 5)
    """
    rows = max(1, pixels // max(width, 1))
    return rows - rows % tile_size if rows >= tile_size else rows


def bands_of(region: tuple[int, int, int, int], rows: int) -> list[tuple[int, int, int, int]]:
    """The bands of ``rows`` rows (the last one fewer) that cover
    ``region`` ``(x, y, width, height)`` from the top, as regions.

    Examples
    --------
    >>> bands_of((0, 0, 10, 7), 3)
    [(0, 0, 10, 3), (0, 3, 10, 3), (0, 6, 10, 1)]
    """
    x, y, width, height = region
    return [(x, top, width, min(rows, y + height - top)) for top in range(y, y + height, rows)]


class BandedRender:
    """A render in bands of rows, from the top (iterate: ``(height, width,
    3)`` float32 XYZ arrays), so that a picture of any size goes to its
    file with only a band or two in memory. While the caller works on one
    band (writing it to its file, say), the next is rendered on a thread
    of its own, so that the writing does not wait for the tracing nor the
    tracing for the writing; no band beyond the next is rendered before it
    is asked for, and a caller that stops early (or is interrupted) stops
    the band in hand within a tile's time. Every pixel is the very value
    the whole-frame render gives: the core renders each pixel from samples
    that depend only on where they are, adaptive refinement across a
    band's border included. Only the work differs: the pixel corners on a
    row between two bands are traced by both, so :attr:`counters` holds a
    few more primary rays (and what they lead to) than one render of the
    frame.

    After the last band, :attr:`counters` holds the work of all of them
    and :attr:`seconds` their time.

    Examples
    --------
    >>> scene = _core.compile_text(
    ...     "camera at (0, 0, 10) object is white sphere at (0, 0, 0)", "<string>", "."
    ... )
    >>> stream = BandedRender(scene, RenderSettings(width=8, height=7), rows=3)
    >>> [band.shape for band in stream]
    [(3, 8, 3), (3, 8, 3), (1, 8, 3)]
    >>> stream.counters["primary_rays"] > 0
    True
    """

    def __init__(
        self,
        compiled: _core.CompiledScene,
        settings: RenderSettings | None = None,
        progress: Callable[[int, int], object] | None = None,
        rows: int | None = None,
    ) -> None:
        self.settings = planned_settings(compiled, settings or RenderSettings())
        self._inputs = _SpectralInputs(compiled, self.settings)
        self.white = self._inputs.white
        region = self.settings.region or (0, 0, self.settings.width, self.settings.height)
        self.width, self.height = region[2], region[3]
        self.regions = bands_of(region, rows or band_rows(self.width, self.settings.tile_size))
        self.counters: dict[str, int] = {}
        self.seconds = 0.0
        self._progress = progress

    def __iter__(self) -> Iterator[np.ndarray]:
        side = self.settings.tile_size
        tiles = [-(-width // side) * -(-height // side) for _, _, width, height in self.regions]
        total = sum(tiles)
        before = [sum(tiles[:index]) for index in range(len(tiles))]
        stop = threading.Event()

        def band(index: int) -> tuple[np.ndarray, dict[str, int]]:
            progress = _stoppable(_offset(self._progress, before[index], total), stop)
            return self._inputs.render(replace(self.settings, region=self.regions[index]), progress)

        if not self.regions:
            return
        worker = _BandWorker(band)
        worker.ask(0)
        try:
            for index in range(len(self.regions)):
                xyz, counters, seconds = worker.result()
                # The next band renders while this one is used.
                if index + 1 < len(self.regions):
                    worker.ask(index + 1)
                self.seconds += seconds
                for name, value in counters.items():
                    self.counters[name] = self.counters.get(name, 0) + value
                yield xyz
        finally:
            # Stopped early (the caller's failure, Ctrl-C, or a generator
            # closed): the band in hand stops at its next progress report.
            stop.set()
            worker.close()


class _Stopped(Exception):
    """Raised by a band's progress report to stop its render."""


class _BandWorker:
    """The thread that renders a :class:`BandedRender`'s bands, one at a
    time as they are asked for (:meth:`ask`), the results taken in the
    same order (:meth:`result`). One thread for all of them: threads that
    each allocated a band kept about 35 MiB more of the process's memory
    at 4096 x 4096 (the C library's per-thread heaps)."""

    def __init__(self, render: Callable[[int], tuple[np.ndarray, dict[str, int]]]) -> None:
        self._asked: queue.SimpleQueue[int | None] = queue.SimpleQueue()
        self._done: queue.SimpleQueue[tuple[np.ndarray, dict[str, int], float] | BaseException] = (
            queue.SimpleQueue()
        )

        def run() -> None:
            while (index := self._asked.get()) is not None:
                started = time.perf_counter()
                try:
                    xyz, counters = render(index)
                    self._done.put((xyz, counters, time.perf_counter() - started))
                except BaseException as error:  # given to whoever waits, on their thread
                    self._done.put(error)

        # A daemon, so that an interpreter leaving at once is not held by
        # a band that no one will use (it stops at its next report).
        self._thread = threading.Thread(target=run, name="portray band", daemon=True)
        self._thread.start()

    def ask(self, index: int) -> None:
        """Renders band ``index`` next."""
        self._asked.put(index)

    def result(self) -> tuple[np.ndarray, dict[str, int], float]:
        """The XYZ, counters and rendering seconds of the band asked for
        first of those not yet taken, once rendered; raises what its
        render raised."""
        outcome = self._done.get()
        if isinstance(outcome, BaseException):
            raise outcome
        return outcome

    def close(self) -> None:
        """Ends the thread once the band in hand (if any) is done."""
        self._asked.put(None)
        self._thread.join()


def _stoppable(
    progress: Callable[[int, int], object] | None, stop: threading.Event
) -> Callable[[int, int], object]:
    """``progress`` (or none) as a report that stops the render, by raising
    :class:`_Stopped`, once ``stop`` is set: the core calls it every tenth
    of a second and stops within a tile of a report that raises."""

    def report(done: int, total: int) -> object:
        if stop.is_set():
            raise _Stopped
        return None if progress is None else progress(done, total)

    return report


def _offset(
    progress: Callable[[int, int], object] | None, before: int, total: int
) -> Callable[[int, int], object] | None:
    """A band's progress as the whole render's: ``before`` tiles done in
    the bands above, ``total`` in all."""
    if progress is None:
        return None
    report = progress
    return lambda done, _: report(before + done, total)


def render_bands(
    path: str | os.PathLike[str],
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
    rows: int | None = None,
) -> BandedRender:
    """:class:`BandedRender` of a ``.scn`` (compiled first if its ``.csd``
    is stale) or a ``.csd``."""
    return BandedRender(compiled_scene(path), settings, progress, rows)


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
    "BAND_PIXELS",
    "DEFAULT_AA_THRESHOLD",
    "MAX_AA_DEPTH",
    "BandedRender",
    "RenderResult",
    "RenderSettings",
    "StreamedRender",
    "band_rows",
    "bands_of",
    "render",
    "render_bands",
    "render_compiled",
    "render_text",
]
