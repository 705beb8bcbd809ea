"""Motion blur: a frame of an animated scene rendered over its shutter
interval (issue 23; docs/optics.md, "Motion blur").

The scene language evaluates its time functions as it compiles, so a
compiled scene is the model at one time. A frame's exposure, from its
opening ``t_k = (k - 1) / rate`` for ``shutter / 360 / rate`` seconds, is
cut into ``K`` equal time slices and the scene compiled at the middle of
each (:func:`frame_slices`); the distributed sampler gives every ray of a
pixel a time of its own, from a pattern stratified across the pixel's
rays like every other, and traces it wholly in the slice that time falls
in (:func:`render_slices`). ``K`` is ``RenderSettings.time_slices``: the
samples per pixel up to 64, or ``time_samples``.

A frame whose slices would all be one model (a shutter angle of 0, a scene
with no function of time, or one where nothing moves while the shutter is
open) is its sharp frame: one slice, rendered exactly as
:func:`portray.rendering.render_compiled` renders the frame's model at
``t_k``, bit for bit and at the same cost.

Examples
--------
>>> import pathlib, tempfile
>>> import portray
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> _ = (folder / "ball.scn").write_text(
...     "sequence frames 2 rate 24 shutter 180\\n"
...     "camera at (0, 0, 10)\\n"
...     "light point intensity 80 white at (5, 5, 5)\\n"
...     "object is white sphere at (expr(-2 + 96 * t), 0, 0)"
... )
>>> settings = portray.RenderSettings(width=16, height=16, spp=8)
>>> slices = frame_slices(folder / "ball.scn", 2, settings=settings)
>>> len(slices.scenes), slices.blurred
(8, True)
>>> render_frame(folder / "ball.scn", 2, settings=settings).xyz.shape
(16, 16, 3)
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from portray import _core
from portray.plan import MotionBlur, planned_settings
from portray.rendering import BandedRender, RenderResult, _SpectralInputs, render_compiled
from portray.scene.loader import Sequence, checked_scene_path
from portray.settings import RenderSettings


@dataclass(frozen=True)
class FrameSlices:
    """A frame of an animated scene as time slices (:func:`frame_slices`)."""

    scenes: tuple[_core.CompiledScene, ...]
    """The models at the middles of the slices, in time order; or the one
    model at the frame's opening when the frame is sharp."""
    times: tuple[float, ...]
    """Each model's time, in seconds from the start of the sequence."""
    frame: int
    """The frame, from 1."""
    sequence: Sequence
    """The sequence it belongs to: the override, the scene's own statement,
    or one frame at 24 a second."""
    opening: float
    """When its shutter opens: ``(frame - 1) / rate`` seconds."""
    exposure: float
    """How long it stays open: ``shutter / 360 / rate`` seconds."""
    animated: bool
    """Whether any number or point of the scene is a function of time."""
    still: str | None
    """Why the frame has one slice (``None``: it is blurred): ``"static"``
    (no function of time), ``"closed shutter"`` (a shutter angle of 0),
    ``"one time sample"`` (``time_samples`` 1) or ``"still"`` (every slice
    compiles to the model at the opening)."""

    @property
    def blurred(self) -> bool:
        """Whether the frame is rendered from more than one model."""
        return len(self.scenes) > 1

    @property
    def motion(self) -> MotionBlur:
        """The frame's motion blur as the render plan names it
        (``portray.plan.plan_for(..., motion=...)``)."""
        return MotionBlur(
            len(self.scenes), self.opening, self.exposure, self.sequence.shutter, self.still
        )


def frame_slices(
    scene_path: str | os.PathLike[str],
    frame: int,
    *,
    sequence: Sequence | None = None,
    settings: RenderSettings | None = None,
) -> FrameSlices:
    """Compiles frame ``frame`` (from 1) of a ``.scn`` file as the time
    slices of its shutter interval, writing nothing.

    The interval ``[t_k, t_k + exposure]`` (``t_k = (frame - 1) / rate``,
    ``exposure = shutter / 360 / rate``, under ``sequence`` or else the
    scene's own ``sequence`` statement) is cut into
    ``settings.time_slices`` equal parts and the scene compiled at the
    middle of each, on every core. A frame whose slices would all be the
    same model has one: the frame's model at ``t_k``, which
    :func:`portray.scene.loader.compile_frame` gives too.

    Parameters
    ----------
    scene_path
        The ``.scn`` file.
    frame
        The frame, from 1.
    sequence
        Overrides the scene's ``sequence`` statement (the command line's).
    settings
        Where the number of slices comes from (``time_samples``, ``spp``);
        the defaults without.

    Returns
    -------
    FrameSlices
        The models, their times, and why there is only one if so.

    Raises
    ------
    SceneError
        The description is malformed, there is no such frame, or a value is
        out of range at the frame or at a time while its shutter is open
        (the message then names the frame and the time).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "stop.scn").write_text(
    ...     "sequence frames 3 rate 2\\n"
    ...     "object is sphere at spline(0: (0, 0, 0), 0.5: (1, 0, 0))"
    ... )
    >>> moving = frame_slices(folder / "stop.scn", 1, settings=RenderSettings(spp=4))
    >>> moving.times, moving.still
    ((0.03125, 0.09375, 0.15625, 0.21875), None)
    >>> frame_slices(folder / "stop.scn", 3).still
    'still'
    >>> sharp = frame_slices(folder / "stop.scn", 1, sequence=Sequence(3, 2.0, shutter=0.0))
    >>> sharp.times, sharp.still
    ((0.0,), 'closed shutter')
    """
    path = checked_scene_path(scene_path)
    count = (settings or RenderSettings()).time_slices
    override = None if sequence is None else (sequence.frames, sequence.rate, sequence.shutter)
    scenes, times, (frames, rate, shutter), opening, exposure, animated, still = (
        _core.compile_frame_slices(os.fspath(path), os.fspath(path), frame, count, override)
    )
    return FrameSlices(
        tuple(scenes),
        tuple(times),
        frame,
        Sequence(frames, rate, shutter),
        opening,
        exposure,
        animated,
        still,
    )


def slice_settings(slices: FrameSlices, settings: RenderSettings | None = None) -> RenderSettings:
    """The settings a frame's slices render with: with ``settings.plan``,
    the spectral layout the plan chooses for every slice when it chooses
    the same for each (their colours may change with time), else the one
    asked for.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "grey.scn").write_text(
    ...     "object is gray sphere at (expr(t), 0, 0)"
    ... )
    >>> slice_settings(frame_slices(folder / "grey.scn", 1)).bands.count
    1
    """
    settings = settings or RenderSettings()
    first, *others = (planned_settings(scene, settings) for scene in slices.scenes)
    return first if all(other == first for other in others) else replace(settings, plan=False)


class _SliceInputs:
    """The spectra of every slice of a frame with one band layout, made
    once for every region of it that is rendered (as
    :class:`portray.rendering._SpectralInputs` for one scene)."""

    def __init__(self, slices: FrameSlices, settings: RenderSettings) -> None:
        inputs = [_SpectralInputs(scene, settings) for scene in slices.scenes]
        self.scenes = list(slices.scenes)
        self.white: np.ndarray = inputs[0].white
        self.arguments = {
            "xyz_weights": inputs[0].arguments["xyz_weights"],
            **{
                name: [each.arguments[name] for each in inputs]
                for name in ("materials", "lights", "ambient", "background")
            },
        }

    def render(
        self, settings: RenderSettings, progress: Callable[[int, int], object] | None
    ) -> tuple[np.ndarray, dict[str, int]]:
        """The ``(height, width, 3)`` XYZ of ``settings``' region (or frame)."""
        data, counters = _core.render_slices(
            self.scenes,
            **self.arguments,  # type: ignore[arg-type]
            settings=settings,
            progress=progress,
        )
        _, _, width, height = settings.region or (0, 0, settings.width, settings.height)
        xyz = np.frombuffer(data, dtype=np.float32).reshape(height, width, 3)
        return xyz, counters


def render_slices(
    slices: FrameSlices,
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> RenderResult:
    """Renders a frame from its time slices; releases the interpreter lock
    meanwhile.

    One slice is rendered by :func:`portray.rendering.render_compiled`
    itself (the sharp frame). With more, every pixel is estimated by the
    distributed sampler from ``settings.spp`` rays (or adaptively, with
    ``spp_error``), each at its own time in the shutter interval, traced in
    the slice that time falls in: the same picture for any thread count,
    tile, band or region.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "ball.scn").write_text(
    ...     "camera at (0, 0, 10)\\nobject is white sphere at (expr(-2 + 96 * t), 0, 0)"
    ... )
    >>> settings = RenderSettings(width=12, height=8, spp=4)
    >>> result = render_slices(frame_slices(folder / "ball.scn", 1, settings=settings), settings)
    >>> result.counters["distributed_pixels"], result.counters["primary_rays"]
    (96, 384)
    """
    settings = settings or RenderSettings()
    if not slices.blurred:
        return render_compiled(slices.scenes[0], settings, progress)
    settings = slice_settings(slices, settings)
    inputs = _SliceInputs(slices, settings)
    started = time.perf_counter()
    xyz, counters = inputs.render(settings, progress)
    seconds = time.perf_counter() - started
    return RenderResult(xyz, inputs.white, counters, settings, seconds)


def render_frame(
    scene_path: str | os.PathLike[str],
    frame: int,
    *,
    sequence: Sequence | None = None,
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> RenderResult:
    """Renders frame ``frame`` (from 1) of a ``.scn`` file with its motion
    blur: :func:`render_slices` of :func:`frame_slices`.

    Parameters
    ----------
    scene_path
        The ``.scn`` file.
    frame
        The frame, from 1.
    sequence
        Overrides the scene's ``sequence`` statement (frames, rate, shutter
        angle; a shutter of 0 gives sharp frames).
    settings
        The render's settings; ``spp`` rays a pixel sample the shutter
        interval, over ``time_slices`` slices.
    progress
        Called with (tiles done, tiles in all) as the render goes.

    Returns
    -------
    RenderResult
        The frame's XYZ image, its white, the work counters, the settings
        it was rendered with and its seconds.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "ball.scn").write_text(
    ...     "sequence frames 4 rate 24\\ncamera at (0, 0, 10)\\n"
    ...     "object is white sphere at (expr(-2 + 96 * t), 0, 0)"
    ... )
    >>> settings = RenderSettings(width=16, height=12, spp=8)
    >>> blurred = render_frame(folder / "ball.scn", 2, settings=settings)
    >>> sharp = render_frame(
    ...     folder / "ball.scn", 2, sequence=Sequence(4, 24.0, shutter=0.0), settings=settings
    ... )
    >>> bool((blurred.xyz != sharp.xyz).any()), sharp.counters["distributed_pixels"]
    (True, 0)
    """
    slices = frame_slices(scene_path, frame, sequence=sequence, settings=settings)
    return render_slices(slices, settings, progress)


class FrameBands(BandedRender):
    """A frame with its motion blur rendered in bands of rows from the top
    (:class:`portray.rendering.BandedRender`, the command line's streamed
    render): every pixel the very value :func:`render_slices` gives.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "ball.scn").write_text(
    ...     "camera at (0, 0, 10)\\nobject is white sphere at (expr(-2 + 96 * t), 0, 0)"
    ... )
    >>> settings = RenderSettings(width=8, height=7, spp=4)
    >>> slices = frame_slices(folder / "ball.scn", 1, settings=settings)
    >>> [band.shape for band in FrameBands(slices, settings, rows=3)]
    [(3, 8, 3), (3, 8, 3), (1, 8, 3)]
    """

    def __init__(
        self,
        slices: FrameSlices,
        settings: RenderSettings | None = None,
        progress: Callable[[int, int], object] | None = None,
        rows: int | None = None,
    ) -> None:
        super().__init__(slices.scenes[0], settings, progress, rows)
        if slices.blurred:
            self.settings = slice_settings(slices, settings)
            self._inputs = _SliceInputs(slices, self.settings)  # type: ignore[assignment]
            self.white = self._inputs.white


__all__ = [
    "FrameBands",
    "FrameSlices",
    "frame_slices",
    "render_frame",
    "render_slices",
    "slice_settings",
]
