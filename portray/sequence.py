"""Rendering a scene's frames: time on the command line and in the library.

A scene with a ``sequence`` statement (docs/scene-language.md, "Time") is
a sequence of frames; frame ``k`` is the scene at ``t = (k - 1) / rate``.
This module is where such frames are chosen, checked and rendered:

* :func:`sequence_override` merges ``--frames``, ``--rate`` and
  ``--shutter`` with the scene's own statement and checks them;
* :func:`frame_range` reads ``FIRST-LAST``; :func:`frame_names` fills a
  printf-style output name (``out/frame-%04d.exr``) for each frame;
* :class:`SceneFrames` gives frame ``k``'s compiled scene, every frame
  checked first;
* :func:`render_sequence` is the one place a sequence is rendered: every
  frame checked to compile and every output checked to be writable
  before the first is traced, then frame after frame, each written
  through the one atomic writer as it is done.

Examples
--------
>>> frame_range("1-240"), frame_range("7")
((1, 240), (7, 7))
>>> [str(name) for name in frame_names("out/frame-%04d.exr", [1, 2])]
['out/frame-0001.exr', 'out/frame-0002.exr']
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from portray import _core
from portray.errors import PortrayError
from portray.scene.loader import (
    MOST_FRAME_NUMBER,
    FrameCompilation,
    Sequence,
    check_frames,
    compile_frame,
)

if TYPE_CHECKING:
    import numpy as np

    from portray.display import DeviceProfile, DisplayOptions
    from portray.distributed import Cluster
    from portray.settings import RenderSettings

STILL = Sequence(frames=1, rate=24.0, shutter=180.0)
"""The sequence of a scene without a ``sequence`` statement: one frame
(the core's ``SINGLE_FRAME``); ``--frames``, ``--rate`` and ``--shutter``
given for such a scene replace these."""

MOST_FRAMES = MOST_FRAME_NUMBER
"""The most frames a sequence may have (the scene language's limit)."""

_FIELD = re.compile(r"%(%|0?[0-9]*d)")


def frame_range(text: str) -> tuple[int, int]:
    """``FIRST-LAST`` (frame numbers from 1, ``FIRST <= LAST``), or one frame ``N``.

    Examples
    --------
    >>> frame_range("1-48"), frame_range(" 12 ")
    ((1, 48), (12, 12))
    >>> frame_range("48-1")
    Traceback (most recent call last):
    devices.errors.PortrayError: --sequence 48-1: the range is reversed; give FIRST-LAST ...
    >>> frame_range("0-3")
    Traceback (most recent call last):
    devices.errors.PortrayError: --sequence 0-3: frames are numbered from 1
    """
    first, dash, last = text.strip().partition("-")
    if not first.strip().isdigit() or (dash and not last.strip().isdigit()):
        raise PortrayError(
            f"--sequence {text}: expected FIRST-LAST, frame numbers such as 1-48, or one frame"
        )
    start = int(first)
    end = int(last) if dash else start
    if start > end:
        raise PortrayError(
            f"--sequence {text}: the range is reversed; give FIRST-LAST with FIRST <= LAST "
            "(e.g. 1-48)"
        )
    if start < 1:
        raise PortrayError(f"--sequence {text}: frames are numbered from 1")
    if end > MOST_FRAMES:
        raise PortrayError(f"--sequence {text}: a sequence has at most {MOST_FRAMES} frames")
    return start, end


def has_frame_field(name: str | os.PathLike[str]) -> bool:
    """Whether an output name holds a printf-style frame number field:
    ``%d``, or ``%0Nd`` for one of ``N`` digits with leading zeros (``%%``
    is a plain ``%``).

    Examples
    --------
    >>> has_frame_field("out/frame-%04d.exr"), has_frame_field("out/100%%.exr")
    (True, False)
    """
    return any(match[1] != "%" for match in _FIELD.finditer(os.fspath(name)))


def frame_name(name: str | os.PathLike[str], frame: int) -> Path:
    """``name`` with its frame number field (:func:`has_frame_field`) filled
    in for ``frame`` and every ``%%`` made ``%``; a name without a field is
    the name itself.

    Raises
    ------
    PortrayError
        The name holds more than one frame number field.

    Examples
    --------
    >>> [str(frame_name(name, 7)) for name in ("f-%d.png", "f-%03d.png", "f.exr")]
    ['f-7.png', 'f-007.png', 'f.exr']
    """
    text = os.fspath(name)
    if sum(match[1] != "%" for match in _FIELD.finditer(text)) > 1:
        raise PortrayError(
            f"{text}: the output name holds more than one frame number field; give one, e.g. %04d"
        )
    if not has_frame_field(text):
        return Path(text)

    def fill(match: re.Match[str]) -> str:
        return "%" if match[1] == "%" else f"%{match[1]}" % frame

    return Path(_FIELD.sub(fill, text))


def frame_names(name: str | os.PathLike[str], frames: Iterable[int]) -> list[Path]:
    """The output name of each of ``frames``, from a printf-style ``name``
    (``out/frame-%04d.exr``, as POV-Ray and ffmpeg take them).

    Raises
    ------
    PortrayError
        Several frames and a name without a frame number field (every
        frame would overwrite the one before), or a name with several.

    Examples
    --------
    >>> [str(path) for path in frame_names("take-%d", [9, 10])]
    ['take-9', 'take-10']
    >>> frame_names("still.exr", [1, 2])
    Traceback (most recent call last):
    devices.errors.PortrayError: still.exr: 2 frames need 2 names: put the frame number in the ...
    """
    numbers = list(frames)
    if len(numbers) > 1 and not has_frame_field(name):
        path = Path(name)
        example = path.with_name(f"{path.stem}-%04d{path.suffix}")
        first = frame_name(example, numbers[0]).name
        second = frame_name(example, numbers[1]).name
        raise PortrayError(
            f"{os.fspath(name)}: {len(numbers)} frames need {len(numbers)} names: put the frame "
            f"number in the output name, e.g. {example.name} for {first}, {second}, ..."
        )
    return [frame_name(name, frame) for frame in numbers]


def checked_sequence(sequence: Sequence) -> Sequence:
    """``sequence`` if its numbers can be a sequence's: 1 to
    :data:`MOST_FRAMES` frames, a finite rate above 0, and a shutter of 0 to 360 degrees.

    Examples
    --------
    >>> checked_sequence(Sequence(48, 24.0, 180.0)).rate
    24.0
    >>> checked_sequence(Sequence(48, -1.0, 180.0))
    Traceback (most recent call last):
    devices.errors.PortrayError: --rate -1: expected a number of frames a second above 0
    >>> checked_sequence(Sequence(48, 24.0, 400.0))
    Traceback (most recent call last):
    devices.errors.PortrayError: --shutter 400: expected a shutter angle of 0 to 360 degrees
    """
    if not 1 <= sequence.frames <= MOST_FRAMES:
        raise PortrayError(f"--frames {sequence.frames}: expected 1 to {MOST_FRAMES} frames")
    if not (math.isfinite(sequence.rate) and sequence.rate > 0):
        raise PortrayError(
            f"--rate {_number(sequence.rate)}: expected a number of frames a second above 0"
        )
    if not 0 <= sequence.shutter <= 360:
        raise PortrayError(
            f"--shutter {_number(sequence.shutter)}: expected a shutter angle of 0 to 360 degrees"
        )
    return sequence


def sequence_override(
    scene: str | os.PathLike[str],
    *,
    frames: int | None = None,
    rate: float | None = None,
    shutter: float | None = None,
) -> Sequence | None:
    """The sequence that ``frames``, ``rate`` and ``shutter`` (the command
    line's ``--frames``, ``--rate``, ``--shutter``) make of the scene's own
    ``sequence`` statement: each one given replaces the statement's (or,
    for a scene without one, :data:`STILL`'s); ``None`` when none is given
    (the scene's own then holds, unread).

    Raises
    ------
    PortrayError
        A number given that no sequence can have (:func:`checked_sequence`).
    SceneError
        The scene does not compile (read only when something is given).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "roll.scn").write_text(
    ...     "sequence frames 48 rate 24\\nobject is sphere at (0, 0, 0)"
    ... )
    >>> sequence_override(folder / "roll.scn", rate=12)
    Sequence(frames=48, rate=12.0, shutter=180.0)
    >>> sequence_override(folder / "roll.scn") is None
    True
    """
    if frames is None and rate is None and shutter is None:
        return None
    given = Sequence(
        frames if frames is not None else 1,
        float(rate) if rate is not None else STILL.rate,
        float(shutter) if shutter is not None else STILL.shutter,
    )
    checked_sequence(given)
    own = STILL if _is_csd(scene) else (compile_frame(scene, 1).sequence or STILL)
    return checked_sequence(
        Sequence(
            frames if frames is not None else own.frames,
            float(rate) if rate is not None else own.rate,
            float(shutter) if shutter is not None else own.shutter,
        )
    )


def describe_animation(
    scene: str | os.PathLike[str], sequence: Sequence | None = None
) -> str | None:
    """One line saying that ``scene`` is animated, for ``portray plan`` and
    ``--explain``: its frames, rate and shutter (``sequence``, or its own);
    ``None`` for a still scene without a sequence (and a ``.csd``, which
    holds one time), whose plan says nothing of time.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "roll.scn").write_text(
    ...     "sequence frames 48 rate 24\\nobject is sphere at (expr(t), 0, 0)"
    ... )
    >>> print(describe_animation(folder / "roll.scn"))
    animated: 48 frames at 24 frames a second (2 s), shutter 180 degrees (1/48 s open)
    >>> _ = (folder / "ball.scn").write_text("object is sphere at (0, 0, 0)")
    >>> describe_animation(folder / "ball.scn") is None
    True
    """
    if _is_csd(scene) or (sequence is None and not _may_hold_time(Path(scene))):
        return None
    first = compile_frame(scene, 1, sequence=sequence)
    timing = sequence or first.sequence
    if timing is None and not first.animated:
        return None
    timing = timing or STILL
    kind = "animated" if first.animated else "still (every frame the same picture)"
    plural = "frame" if timing.frames == 1 else "frames"
    shutter = f"shutter {_number(timing.shutter)} degrees"
    if timing.shutter > 0:
        shutter += f" ({_fraction(timing.shutter / 360 / timing.rate)} s open)"
    return (
        f"{kind}: {timing.frames} {plural} at {_number(timing.rate)} frames a second "
        f"({_number(timing.frames / timing.rate)} s), {shutter}"
    )


class SceneFrames:
    """The frames of one scene: :meth:`frame` gives frame ``k``'s compiled
    scene. Made, every frame of the sequence is compiled once (so that a
    value out of range at any time is found before any work; with
    ``check_all=False`` only frame 1) and frame 1 is kept; any other frame
    is compiled again when asked for.

    A scene's frames are 1 to its sequence's length (``sequence``, or its
    own; one frame without a ``sequence`` statement). With ``repeat_still``
    (a shoot's sequence of a still picture), a scene with neither a
    ``sequence`` statement nor a function of time, and a ``.csd`` (which
    holds one time), is the same picture at every frame, any frame number
    from 0 up.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "roll.scn").write_text(
    ...     "sequence frames 3 rate 1\\ncamera at spline(0: (0, 0, 1000), 2: (200, 0, 1000))"
    ... )
    >>> frames = SceneFrames(folder / "roll.scn")
    >>> frames.animated, frames.sequence
    (True, Sequence(frames=3, rate=1.0, shutter=180.0))
    >>> [frames.frame(k).to_dict()["camera"]["position"][0] for k in (1, 2, 3)]
    [0.0, 100.0, 200.0]
    >>> frames.check([2, 4])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    devices.errors.PortrayError: ...roll.scn: frame 4: the sequence has frames 1 to 3 (--frames ...
    """

    def __init__(
        self,
        scene: str | os.PathLike[str],
        sequence: Sequence | None = None,
        *,
        check_all: bool = True,
        repeat_still: bool = False,
    ) -> None:
        from portray.compiler import compiled_scene

        self.path = Path(scene)
        self.given = sequence
        self.repeat_still = repeat_still
        if _is_csd(self.path):
            if sequence is not None:
                raise PortrayError(
                    f"{self.path}: a .csd holds one time only; give its .scn to choose frames, "
                    "rate or shutter"
                )
            self.first: _core.CompiledScene = compiled_scene(self.path)
            self.animated = False
            self.sequence: Sequence | None = None
            return
        checked: FrameCompilation = (
            check_frames(self.path, sequence=sequence)
            if check_all
            else compile_frame(self.path, 1, sequence=sequence)
        )
        self.first = checked.scene
        self.animated = checked.animated
        self.sequence = sequence or checked.sequence

    @property
    def sharp(self) -> bool:
        """Whether every frame is the scene at one time: nothing in it is a
        function of time, or the shutter angle is 0 (else what moves while
        the shutter is open blurs: :mod:`portray.motion`)."""
        return not self.animated or (self.sequence or STILL).shutter == 0

    @property
    def still(self) -> bool:
        """Whether every frame is the one picture, whatever its number."""
        return not self.animated and self.sequence is None

    def check(self, frames: Iterable[int]) -> None:
        """Refuses a frame number that the sequence does not have."""
        if self.still and self.repeat_still:
            return
        length = (self.sequence or STILL).frames
        for frame in frames:
            if not 1 <= frame <= length:
                raise PortrayError(
                    f"{self.path}: frame {frame}: the sequence has frames 1 to {length}"
                    + ("" if self.given else " (--frames gives it more)")
                )

    def frame(self, frame: int) -> _core.CompiledScene:
        """Frame ``frame``'s compiled scene (the scene at its time)."""
        if frame == 1 or not self.animated:
            return self.first
        return compile_frame(self.path, frame, sequence=self.given).scene


@dataclass(frozen=True)
class PictureForm:
    """How each frame's picture is written (as ``portray render`` writes
    one): for ``profile`` (default sRGB), linear device RGB in an ``.exr``
    only when ``explicit_display``, the gamut and highlight ``options``,
    LIBIMG's ``run_length`` form, and the file ``attributes`` every frame
    gets (each frame adds ``portray:frame`` and ``portray:time``)."""

    profile: DeviceProfile | None = None
    explicit_display: bool = False
    options: DisplayOptions | None = None
    run_length: bool = False
    attributes: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SequenceRender:
    """What :func:`render_sequence` did."""

    frames: list[int]
    """The frames rendered, in order."""
    written: list[list[Path]]
    """Each frame's files (three for a LIBIMG picture)."""
    width: int
    height: int
    counters: dict[str, int]
    """The work of all the frames, summed."""
    seconds: float
    """Their rendering time, summed."""


def check_sequence(
    scene: str | os.PathLike[str],
    frames: Iterable[int],
    output: str | os.PathLike[str],
    sequence: Sequence | None = None,
    *,
    on_cluster: bool = False,
) -> tuple[SceneFrames, list[Path]]:
    """The checks :func:`render_sequence` makes before any work: every
    frame of the scene compiles, ``frames`` are the sequence's, every
    frame's output (:func:`frame_names`) is a name portray can write and
    its folder takes it, and ``on_cluster`` the frames are sharp (motion
    blur does not render on a cluster yet). Gives the scene's frames and
    the output names.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "roll.scn").write_text(
    ...     "sequence frames 3 rate 1\\nobject is sphere at (0, 0, 0)"
    ... )
    >>> _, names = check_sequence(folder / "roll.scn", [1, 2, 3], folder / "f-%02d.png")
    >>> [name.name for name in names]
    ['f-01.png', 'f-02.png', 'f-03.png']
    """
    from portray.pictures import check_output

    numbers = list(frames)
    if not numbers:
        raise PortrayError("no frames to render")
    names = frame_names(output, numbers)
    # One frame (--frame N) is compiled at its time only; a sequence's
    # every frame is compiled first.
    scene_frames = SceneFrames(scene, sequence, check_all=len(numbers) > 1)
    scene_frames.check(numbers)
    if on_cluster and not scene_frames.sharp:
        raise PortrayError(
            f"{scene}: motion blur does not render on a cluster yet; give --shutter 0 for "
            "sharp frames, or render without --scheduler"
        )
    for name in names:
        check_output(name)
    return scene_frames, names


def render_sequence(
    scene: str | os.PathLike[str],
    frames: Iterable[int],
    output: str | os.PathLike[str],
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], object] | None = None,
    *,
    sequence: Sequence | None = None,
    form: PictureForm | None = None,
    cluster: Cluster | None = None,
    unit: int | None = None,
) -> SequenceRender:
    """Renders ``frames`` of ``scene`` to ``output``, a printf-style name
    (``out/frame-%04d.exr``; :func:`frame_names`): the one place a sequence
    is rendered.

    Before any frame is traced, :func:`check_sequence` checks that every
    frame compiles and every output can be written. Then each frame is
    compiled at its time, rendered in bands (:class:`~portray.rendering.BandedRender`)
    and written as its bands come, through the atomic writer: a frame's
    files appear whole when it is done, and a sequence cut short leaves
    the frames before whole and nothing of the one in hand.

    Parameters
    ----------
    scene
        A ``.scn`` (or a ``.csd``: one time, every frame the same).
    frames
        Frame numbers, from 1, in the order to render them.
    output
        The output name, with a frame number field when several frames.
    settings
        The render settings of every frame.
    progress
        Called with ``(done, total)`` over the whole sequence (a
        :class:`~portray.progress.ProgressBar`, say).
    sequence
        Frames, rate and shutter in place of the scene's own.
    form
        How the pictures are written (default: as ``portray render``).
    cluster
        Render each frame on this Dask cluster (:class:`~portray.distributed.Cluster`,
        its bands written as they come back) rather than in this process: the
        same pictures, bit for bit; ``unit`` is then the side of a square work
        unit (default: the cluster's strips).

    Raises
    ------
    PortrayError
        A frame out of range, an output name or folder that cannot take
        the pictures, a frame that does not compile: all before any work.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from portray.settings import RenderSettings
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "roll.scn").write_text(
    ...     "sequence frames 2 rate 1\\ncamera at (0, 0, 10)\\n"
    ...     "object is white sphere at (expr(t), 0, 0)"
    ... )
    >>> done = render_sequence(
    ...     folder / "roll.scn", [1, 2], folder / "f-%d.exr", RenderSettings(width=8, height=6)
    ... )
    >>> [[path.name for path in paths] for paths in done.written], done.width
    ([['f-1.exr'], ['f-2.exr']], 8)
    """
    from portray.display import load_profile
    from portray.pictures import DEFAULT_OPTIONS, write_xyz_bands
    from portray.settings import RenderSettings

    numbers = list(frames)
    scene_frames, names = check_sequence(
        scene, numbers, output, sequence, on_cluster=cluster is not None
    )
    settings = settings or RenderSettings()
    form = form or PictureForm()
    profile = form.profile or load_profile("srgb")
    timing = scene_frames.sequence or STILL
    counters: dict[str, int] = {}
    seconds = 0.0
    width, height = settings.width, settings.height
    written: list[list[Path]] = []
    for frame, index, render in _frame_renders(
        scene_frames, numbers, settings, progress, cluster, unit
    ):
        attributes = dict(form.attributes)
        if not scene_frames.still:
            attributes["portray:frame"] = str(frame)
            attributes["portray:time"] = f"{(frame - 1) / timing.rate:.6g} s"
        written.append(
            write_xyz_bands(
                names[index],
                _bands(render),
                (render.width, render.height),
                render.white,
                profile,
                explicit_display=form.explicit_display,
                options=form.options or DEFAULT_OPTIONS,
                run_length=form.run_length,
                attributes=attributes,
            )
        )
        seconds += render.seconds
        width, height = render.width, render.height
        for key, value in render.counters.items():
            counters[key] = counters.get(key, 0) + value
    return SequenceRender(numbers, written, width, height, counters, seconds)


def _bands(render: Any) -> Iterator[np.ndarray]:
    yield from render


@dataclass
class _CoherentFrame:
    """A frame of a :class:`~portray.coherence.SequenceRenderer` as a
    streamed render of one band."""

    xyz: np.ndarray
    white: np.ndarray
    counters: dict[str, int]
    seconds: float

    @property
    def width(self) -> int:
        return int(self.xyz.shape[1])

    @property
    def height(self) -> int:
        return int(self.xyz.shape[0])

    def __iter__(self) -> Iterator[np.ndarray]:
        yield self.xyz


def _frame_renders(
    scene_frames: SceneFrames,
    numbers: list[int],
    settings: RenderSettings,
    progress: Callable[[int, int], object] | None,
    cluster: Cluster | None,
    unit: int | None,
) -> Iterator[tuple[int, int, Any]]:
    """Each frame's render, in order, as a streamed render: on ``cluster``
    frame by frame; a sequence whose frames are all sharp (a shutter angle
    of 0, or nothing in the scene a function of time) with frame-to-frame
    coherence (:class:`portray.coherence.SequenceRenderer`, each frame bit
    for bit the frame alone); otherwise each frame over its shutter
    interval, blurred where something moves (:mod:`portray.motion`)."""
    from portray.rendering import BandedRender

    count = len(numbers)
    scene = scene_frames.path
    if cluster is not None or _is_csd(scene):
        for index, frame in enumerate(numbers):
            report = _sequence_progress(progress, index, count)
            compiled = scene_frames.frame(frame)
            yield (
                frame,
                index,
                BandedRender(compiled, settings, report)
                if cluster is None
                else cluster.render_bands(compiled, settings, progress=report, unit=unit),
            )
        return
    if scene_frames.sharp and count > 1:
        from portray.coherence import SequenceRenderer

        renderer = SequenceRenderer(scene, numbers, settings, sequence=scene_frames.given)
        for index, result in enumerate(renderer):
            report = _sequence_progress(progress, index, count)
            if report is not None:
                report(1, 1)
            yield (
                result.frame,
                index,
                _CoherentFrame(result.xyz, result.white, result.counters, result.seconds),
            )
        return
    from portray.motion import FrameBands, frame_slices

    for index, frame in enumerate(numbers):
        report = _sequence_progress(progress, index, count)
        slices = frame_slices(scene, frame, sequence=scene_frames.given, settings=settings)
        yield frame, index, FrameBands(slices, settings, report)


def _sequence_progress(
    progress: Callable[[int, int], object] | None, index: int, count: int
) -> Callable[[int, int], object] | None:
    """Frame ``index`` of ``count``'s progress as the sequence's."""
    if progress is None:
        return None
    report = progress
    return lambda done, total: report(index * total + done, count * total)


_TIME_WORDS = (b"sequence", b"spline", b"expr", b"include")


def _may_hold_time(scene: Path) -> bool:
    """``False`` only when the scene cannot hold time: its text names
    neither ``sequence``, ``spline`` nor ``expr`` (the words time takes,
    in any case) nor ``include`` (whose files might). A plan of a large
    still scene then reads its text rather than parse it again (200,000
    spheres, 12 MB: ``portray plan`` took 0.62 s of CPU with the parse,
    0.27 s with this, 0.17 s before scenes had time)."""
    try:
        # Only a regular file: a device or a pipe (/dev/full, /dev/zero)
        # may never end, and the parse refuses it with a message.
        if not scene.is_file():
            return True
        text = scene.read_bytes()
    except OSError:
        return True  # the parse then says what is wrong
    lowered = text.lower()
    return any(word in lowered for word in _TIME_WORDS)


def _is_csd(scene: str | os.PathLike[str]) -> bool:
    return Path(scene).suffix.lower() == ".csd"


def _number(value: float) -> str:
    """A number as people write it: ``24``, ``23.976``."""
    return f"{value:.6g}"


def _fraction(seconds: float) -> str:
    """A time as a shutter speed is written: ``1/48``, or the seconds."""
    inverse = 1 / seconds
    if abs(inverse - round(inverse)) < 1e-6 * inverse:
        return f"1/{round(inverse)}"
    return _number(seconds)


__all__ = [
    "MOST_FRAMES",
    "STILL",
    "PictureForm",
    "SceneFrames",
    "SequenceRender",
    "check_sequence",
    "checked_sequence",
    "describe_animation",
    "frame_name",
    "frame_names",
    "frame_range",
    "has_frame_field",
    "render_sequence",
    "sequence_override",
]
