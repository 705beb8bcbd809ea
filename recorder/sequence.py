"""The pictures of a sequence shoot: frame after frame of one scene,
rendered as the shoot asks for them (in process), or rendered ahead on a
Dask cluster while the frames before are exposed, always in order and
each once (docs/shoot.md). Only a few frames are ever held, however long
the sequence."""

from __future__ import annotations

import concurrent.futures
import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from portray import _core
from portray.errors import PortrayError

if TYPE_CHECKING:
    import numpy as np

    from portray.distributed import Cluster
    from portray.rendering import RenderResult, RenderSettings
    from portray.sequence import SceneFrames

log = logging.getLogger("recorder.sequence")


class RenderStopped(PortrayError):
    """A frame of the sequence could not be rendered (the cluster went
    away, say) after the shoot began; the message says which."""


AHEAD = 3
"""Frames a cluster renders beyond the one being exposed."""
CLUSTER_TRIES = 3
"""Tries of one frame's render on a cluster whose workers come and go: a
worker just lost can still be on the scheduler's list when the next frame's
scene is sent to every worker, and Dask then fails that call (KeyError)."""


def frame_picture(scene: _core.CompiledScene | SceneFrames, frame: int) -> _core.CompiledScene:
    """The scene as it is at frame ``frame`` of its sequence: the one place
    that gives a frame its picture.

    Of a scene's frames (:class:`portray.sequence.SceneFrames`, what a
    sequence shoot renders), frame ``k`` compiled at its time, ``t = (k - 1)
    / rate`` (docs/scene-language.md, "Time"); a still scene, and a
    compiled scene, which holds one time, show one picture on every frame.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from portray.compiler import compiled_scene
    >>> from portray.sequence import SceneFrames
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = Path(folder, "ball.scn")
    ...     _ = path.write_text("Camera at (0, 0, 10)\\nObject is red sphere at (0, 0, 0)\\n")
    ...     scene = compiled_scene(path)
    ...     roll = Path(folder, "roll.scn")
    ...     _ = roll.write_text("sequence frames 3 rate 1\\nCamera at (expr(10 * t), 0, 10)\\n")
    ...     frames = SceneFrames(roll, repeat_still=True)
    ...     moved = frame_picture(frames, 3).to_dict()["camera"]["position"]
    >>> frame_picture(scene, 12) is scene, moved
    (True, (20.0, 0.0, 10.0))
    """
    if isinstance(scene, _core.CompiledScene):
        return scene
    return scene.frame(frame)


def _blurred(scene: _core.CompiledScene | SceneFrames) -> bool:
    """Whether a sequence's frames are rendered over their shutter interval
    (something in the scene moves and the shutter is open)."""
    return not isinstance(scene, _core.CompiledScene) and not scene.sharp


def parse_sequence(text: str) -> tuple[int, int]:
    """``FIRST-LAST`` (frame numbers, ``FIRST <= LAST``), or one frame ``N``.

    Examples
    --------
    >>> parse_sequence("1-48"), parse_sequence("7")
    ((1, 48), (7, 7))
    >>> parse_sequence("48-1")
    Traceback (most recent call last):
    ValueError: '48-1': expected FIRST-LAST, frame numbers with FIRST <= LAST (e.g. 1-48)
    """
    first, dash, last = text.strip().partition("-")
    try:
        start, end = int(first), int(last) if dash else int(first)
    except ValueError:
        start, end = 1, 0
    if not (0 <= start <= end) or not first.strip().isdigit():
        raise ValueError(
            f"{text!r}: expected FIRST-LAST, frame numbers with FIRST <= LAST (e.g. 1-48)"
        )
    return start, end


def frame_ranges(frames: list[int]) -> str:
    """Frame numbers in increasing order, as ranges.

    Examples
    --------
    >>> frame_ranges([1, 2, 3, 5, 7, 8])
    '1-3, 5, 7-8'
    """
    parts: list[str] = []
    start = previous = None
    for frame in [*frames, None]:
        if start is not None and (frame is None or frame != previous + 1):  # type: ignore[operator]
            parts.append(f"{start}" if start == previous else f"{start}-{previous}")
            start = None
        if frame is not None and start is None:
            start = frame
        previous = frame
    return ", ".join(parts)


class SequencePictures:
    """Picture ``i`` of the shoot is frame ``first + i`` of ``scene`` (a
    compiled scene, or a scene's frames: :func:`frame_picture`), rendered
    with ``settings`` and turned into the recorder's code values by
    ``codes``; call it with a picture's number.
    In process a frame is rendered when it is asked for; with ``cluster``,
    the :data:`AHEAD` frames after it are rendered meanwhile, one at a time
    in order on the whole cluster, so that the exposures seldom wait. A
    frame asked for again (shot again after a spoiled frame) is the one
    held. :meth:`close` drops what is still being rendered.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from portray.compiler import compiled_scene
    >>> from portray.rendering import RenderSettings
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = Path(folder, "ball.scn")
    ...     _ = path.write_text("Camera at (0, 0, 10)\\nObject is red sphere at (0, 0, 0)\\n")
    ...     scene = compiled_scene(path)
    >>> settings = RenderSettings(width=8, height=8)
    >>> with SequencePictures(scene, 1, 3, settings, lambda result: result.xyz) as pictures:
    ...     shapes = [pictures(number).shape for number in (0, 1, 1, 2)]
    >>> shapes, pictures.rendered
    ([(8, 8, 3), (8, 8, 3), (8, 8, 3), (8, 8, 3)], [0, 1, 2])
    """

    def __init__(
        self,
        scene: _core.CompiledScene | SceneFrames,
        first: int,
        pictures: int,
        settings: RenderSettings,
        codes: Callable[[RenderResult], np.ndarray],
        cluster: Cluster | None = None,
    ) -> None:
        self.scene, self.first, self.pictures = scene, first, pictures
        self.settings, self.codes, self.cluster = settings, codes, cluster
        self.held: tuple[int, np.ndarray] | None = None
        self.rendered: list[int] = []  # the pictures rendered, in order
        self._ahead: dict[int, concurrent.futures.Future[np.ndarray]] = {}
        self._pool = (
            concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="portray-render-ahead")
            if cluster is not None
            else None
        )

    def __call__(self, picture: int) -> np.ndarray:
        if self.held is not None and self.held[0] == picture:
            return self.held[1]
        self.held = None
        if self._pool is None:
            codes = self._render(picture)
        else:
            # Frames before this one are not needed any more (shot already).
            for earlier in [p for p in self._ahead if p < picture]:
                self._ahead.pop(earlier).cancel()
            # One thread renders, in the order the frames are shot.
            for number in range(picture, min(picture + 1 + AHEAD, self.pictures)):
                if number not in self._ahead:
                    self._ahead[number] = self._pool.submit(self._render, number)
            codes = self._ahead.pop(picture).result()
        self.held = (picture, codes)
        return codes

    def _render(self, picture: int) -> np.ndarray:
        from portray.rendering import render_compiled

        frame = self.first + picture
        scene = frame_picture(self.scene, frame)
        log.info("rendering frame %d (picture %d)", frame, picture + 1)
        try:
            if self.cluster is None and _blurred(self.scene):
                from portray.motion import render_frame

                assert not isinstance(self.scene, _core.CompiledScene)
                result = render_frame(
                    self.scene.path, frame, sequence=self.scene.given, settings=self.settings
                )
            elif self.cluster is None:
                result = render_compiled(scene, self.settings)
            else:
                result = self._render_on_cluster(self.cluster, scene, frame)
        except PortrayError as error:
            raise RenderStopped(f"frame {frame}: {error}") from None
        self.rendered.append(picture)
        return self.codes(result)

    def _render_on_cluster(
        self, cluster: Cluster, scene: _core.CompiledScene, frame: int
    ) -> RenderResult:
        import time

        attempt = 1
        while True:
            try:
                [result] = cluster.render([(scene, self.settings)])
                return result
            except PortrayError:
                raise
            except Exception as error:  # Dask's own, while its workers change
                if attempt == CLUSTER_TRIES:
                    raise RenderStopped(
                        f"frame {frame}: the cluster failed {CLUSTER_TRIES} times "
                        f"({type(error).__name__}: {error})"
                    ) from None
                log.warning("frame %d: the cluster failed (%r); again", frame, error)
                time.sleep(0.5 * attempt)
                attempt += 1

    def close(self) -> None:
        for future in self._ahead.values():
            future.cancel()
        self._ahead.clear()
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)

    def __enter__(self) -> SequencePictures:
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()
