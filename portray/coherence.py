"""Frame-to-frame coherence: a sequence's frames rendered one after another,
each bit for bit as it renders alone, tracing again only what may have
changed (issue 23, item 3; docs/coherence.md).

:class:`SequenceRenderer` compiles every frame first (a frame is the scene
at its time), then renders them in order. Between two frames the core
notes what changed: objects (the boxes they leave and take), lights, and
what every pixel sees (camera, settings, fog, ambient, background, the
scene's size). While a frame is traced each pixel records the first later
frame in which one of its rays — camera, reflected, refracted, shadow —
meets a changed box, or shades a surface under a changed light; later
frames trace again only the tiles holding such a pixel, and keep the
other pixels' bits. The world (objects and hierarchy) of a frame whose
objects did not change is the frame before's.

Examples
--------
>>> import pathlib, tempfile
>>> import numpy as np
>>> import portray
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> path = folder / "roll.scn"
>>> _ = path.write_text(
...     "sequence frames 3 rate 4\\n"
...     "camera at (0, 0, 1000)\\n"
...     "light point intensity 1e6 white at (500, 500, 1000)\\n"
...     "object is dull red sphere at (expr(-300 + 200 * t), 0, 0) scale (60, 60, 60)\\n"
...     "object is dull white block at (0, 0, -200) scale (400, 400, 10)\\n"
... )
>>> settings = portray.RenderSettings(width=32, height=24, tile_size=8)
>>> frames = list(SequenceRenderer(path, settings=settings))
>>> [result.frame for result in frames]
[1, 2, 3]
>>> frames[0].whole, frames[1].traced_pixels < 32 * 24
(True, True)
>>> alone = render_frame(path, 3, settings)
>>> bool(np.array_equal(frames[2].xyz.view(np.uint32), alone.xyz.view(np.uint32)))
True
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from portray import _core
from portray.plan import planned_settings
from portray.rendering import RenderResult, _SpectralInputs, render_compiled
from portray.scene.loader import Sequence, compile_frame
from portray.settings import RenderSettings


@dataclass(frozen=True)
class FrameResult:
    """One frame of a sequence, as :class:`SequenceRenderer` rendered it."""

    frame: int
    """The frame's number (from 1)."""
    xyz: np.ndarray
    """``(height, width, 3)`` float32 CIE XYZ, as the frame renders alone."""
    white: np.ndarray
    """XYZ of the scene white (a flat spectrum of 1)."""
    counters: dict[str, int]
    """The work of the rays traced for this frame."""
    traced_pixels: int
    """How many pixels were traced; the others kept the frame before's bits."""
    whole: bool
    """Whether every pixel was traced (the first frame, or a change that
    every pixel sees: camera, settings, fog, ambient, background)."""
    world_reused: bool
    """Whether the frame before's objects and hierarchy served."""
    seconds: float
    """The frame's rendering time."""


def sequence_frames(path: str | os.PathLike[str], sequence: Sequence | None = None) -> list[int]:
    """The frame numbers of a ``.scn`` file's sequence (under ``sequence`` or
    its own ``sequence`` statement): ``[1]`` for a scene without one.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "still.scn"
    >>> _ = path.write_text("object is sphere at (0, 0, 0)")
    >>> sequence_frames(path)
    [1]
    >>> sequence_frames(path, Sequence(frames=3, rate=24.0, shutter=180.0))
    [1, 2, 3]
    """
    if sequence is None:
        sequence = compile_frame(path, 1).sequence
    return list(range(1, 1 + (1 if sequence is None else sequence.frames)))


def render_frame(
    path: str | os.PathLike[str],
    frame: int,
    settings: RenderSettings | None = None,
    *,
    sequence: Sequence | None = None,
) -> RenderResult:
    """Renders frame ``frame`` (from 1) of a ``.scn`` file alone: what each
    frame of :class:`SequenceRenderer` equals, bit for bit.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import portray
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "ball.scn"
    >>> _ = path.write_text("sequence frames 2 rate 1\\nobject is sphere at (expr(t), 0, 0)")
    >>> render_frame(path, 2, portray.RenderSettings(width=4, height=4)).xyz.shape
    (4, 4, 3)
    """
    compiled = compile_frame(path, frame, sequence=sequence).scene
    return render_compiled(compiled, settings)


class SequenceRenderer:
    """Renders the frames of a ``.scn`` file's sequence in order with
    frame-to-frame coherence; each frame is bit for bit the frame rendered
    alone (:func:`render_frame`).

    Parameters
    ----------
    path
        The scene description.
    frames
        The frame numbers (from 1) to render, in this order; every frame of
        the sequence by default.
    settings
        The render settings of every frame (planned per frame, as a render
        of that frame alone plans them).
    sequence
        The sequence's frames, rate and shutter, overriding the scene's.

    Notes
    -----
    Every frame is compiled, and its spectra made, when the renderer is
    made; then each :meth:`render_next` traces one. The renderer holds one
    picture and one ``u32`` per pixel (the frame until which the pixel's
    value holds) besides the frames' scenes.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import portray
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "still.scn"
    >>> _ = path.write_text("sequence frames 4 rate 2\\nobject is sphere at (0, 0, 0)")
    >>> renderer = SequenceRenderer(path, settings=portray.RenderSettings(width=8, height=8))
    >>> len(renderer), [r.traced_pixels for r in renderer]
    (4, [64, 0, 0, 0])
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        frames: Iterable[int] | None = None,
        settings: RenderSettings | None = None,
        *,
        sequence: Sequence | None = None,
    ) -> None:
        numbers = list(sequence_frames(path, sequence) if frames is None else frames)
        arguments = []
        self._whites: list[np.ndarray] = []
        self._sizes: list[tuple[int, int]] = []
        for number in numbers:
            compiled = compile_frame(path, number, sequence=sequence).scene
            planned = planned_settings(compiled, settings or RenderSettings())
            inputs = _SpectralInputs(compiled, planned)
            given = inputs.arguments
            arguments.append(
                (
                    compiled,
                    given["xyz_weights"],
                    given["materials"],
                    given["lights"],
                    given["ambient"],
                    given["background"],
                    planned,
                )
            )
            self._whites.append(inputs.white)
            _, _, width, height = planned.region or (0, 0, planned.width, planned.height)
            self._sizes.append((width, height))
        self.frames: list[int] = numbers
        """The frame numbers, in the order they render."""
        self._core = _core.SequenceRenderer(arguments)  # type: ignore[arg-type]

    def __len__(self) -> int:
        return len(self.frames)

    def __iter__(self) -> Iterator[FrameResult]:
        """The frames not yet rendered, rendered one after another."""
        while self._core.next_frame < len(self.frames):
            yield self.render_next()

    def render_next(self) -> FrameResult:
        """Renders the next frame.

        Raises
        ------
        ValueError
            Every frame is rendered already.
        """
        started = time.perf_counter()
        data, counters, report = self._core.render_next()
        seconds = time.perf_counter() - started
        index = int(report["frame"])
        width, height = self._sizes[index]
        xyz = np.frombuffer(data, dtype=np.float32).reshape(height, width, 3)
        return FrameResult(
            frame=self.frames[index],
            xyz=xyz,
            white=self._whites[index],
            counters=counters,
            traced_pixels=int(report["traced_pixels"]),
            whole=bool(report["whole"]),
            world_reused=bool(report["world_reused"]),
            seconds=seconds,
        )


__all__ = ["FrameResult", "SequenceRenderer", "render_frame", "sequence_frames"]
