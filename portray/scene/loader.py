"""Reading scenes into the Python scene model (:func:`load`, :func:`loads`),
and the checks and readers of scene files that the compiler shares.

A scene comes three ways: ``portray.compile_scene`` writes the ``.csd``;
``portray.compiled_scene`` gives the core's compiled scene, which the
renderer takes; :func:`load` and :func:`loads`, here, give the Python model
(:class:`~portray.scene.model.Scene`) and write nothing.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from portray import _core
from portray.errors import CsdError, PortrayError

if TYPE_CHECKING:
    from portray.scene.model import Scene


def checked_scene_path(path: str | os.PathLike[str]) -> Path:
    """The scene path, or a clear error if it cannot be one."""
    text = os.fspath(path)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise PortrayError(f"{text!r}: the file name is not valid UTF-8; rename the file") from None
    scene = Path(text)
    if text == "" or scene.name in ("", ".", ".."):
        raise PortrayError(f"{text!r}: expected the name of a scene description file")
    try:
        scene.resolve(strict=False)
    except (OSError, RuntimeError) as error:
        raise PortrayError(f"{scene}: cannot follow the path: {error}") from None
    if scene.is_dir():
        raise PortrayError(f"{scene}: cannot read the scene file: it is a directory")
    return scene


def compile_file(path: str | os.PathLike[str]) -> _core.CompiledScene:
    """Compiles a ``.scn`` file in the core, writing nothing (the compiler's
    step and :func:`load`'s)."""
    scene = checked_scene_path(path)
    return _core.compile_file(os.fspath(scene), os.fspath(scene))


MOST_FRAME_NUMBER = 1_000_000
"""The highest frame number a sequence can have (the language's most frames)."""


@dataclass(frozen=True)
class Sequence:
    """A scene's sequence (its ``sequence`` statement, docs/scene-language.md
    "Time"): ``frames`` frames, ``rate`` a second, a shutter open ``shutter``
    degrees of each frame's 360."""

    frames: int
    rate: float
    shutter: float = 180.0


@dataclass(frozen=True)
class FrameCompilation:
    """One frame of a scene, compiled."""

    scene: _core.CompiledScene
    """The scene at the frame's time."""
    sequence: Sequence | None
    """The scene's own ``sequence`` statement, if it has one."""
    animated: bool
    """Whether any of its numbers is a function of time."""


def _frame_compilation(
    result: tuple[_core.CompiledScene, tuple[int, float, float] | None, bool],
) -> FrameCompilation:
    scene, sequence, animated = result
    return FrameCompilation(
        scene, None if sequence is None else Sequence(*sequence), animated=animated
    )


def _sequence_tuple(sequence: Sequence | None) -> tuple[int, float, float] | None:
    return None if sequence is None else (sequence.frames, sequence.rate, sequence.shutter)


def compile_frame(
    path: str | os.PathLike[str], frame: int, *, sequence: Sequence | None = None
) -> FrameCompilation:
    """Compiles frame ``frame`` (from 1) of a ``.scn`` file, writing nothing.

    Frame ``k`` is the scene at ``t = (k - 1) / rate`` seconds, under
    ``sequence`` (the command line's) or else the scene's own ``sequence``
    statement; a scene without one is one frame.

    Raises
    ------
    SceneError
        The description is malformed, or out of range at that frame (the
        message then ends ``(at frame k, t = ... s)``), or there is no such
        frame.
    PortrayError
        ``frame`` is below 1 or above :data:`MOST_FRAME_NUMBER`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "fall.scn").write_text(
    ...     "sequence frames 3 rate 2\\nobject is sphere at (0, expr(10 - t), 0)"
    ... )
    >>> result = compile_frame(folder / "fall.scn", 3)
    >>> result.sequence, result.animated
    (Sequence(frames=3, rate=2.0, shutter=180.0), True)
    >>> result.scene.primitive_count
    1
    """
    scene = checked_scene_path(path)
    if not 1 <= frame <= MOST_FRAME_NUMBER:
        raise PortrayError(
            f"{scene}: found frame {frame}, expected a frame from 1 to the sequence's length"
        )
    return _frame_compilation(
        _core.compile_file_frame(
            os.fspath(scene), os.fspath(scene), frame, _sequence_tuple(sequence)
        )
    )


def check_frames(
    path: str | os.PathLike[str], *, sequence: Sequence | None = None
) -> FrameCompilation:
    """Compiles every frame of a ``.scn`` file (under ``sequence`` or the
    scene's own), so that a value out of range at any frame is found before
    rendering; gives frame 1.

    Raises
    ------
    SceneError
        At the first frame that does not compile, which the message names.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "fade.scn").write_text("sequence frames 5 rate 2\\nfog expr(2 - t)")
    >>> from portray.errors import SceneError
    >>> try:
    ...     check_frames(folder / "fade.scn")
    ... except SceneError as error:
    ...     print(str(error).split(": ", 1)[1])
    found expr(2 - t) for the fog distance, expected a number greater than 0 (at frame 5, t = 2 s)
    >>> check_frames(folder / "fade.scn", sequence=Sequence(4, 2.0)).animated
    True
    """
    scene = checked_scene_path(path)
    return _frame_compilation(
        _core.check_file_frames(os.fspath(scene), os.fspath(scene), _sequence_tuple(sequence))
    )


def read_csd_file(path: str | os.PathLike[str]) -> _core.CompiledScene:
    """Reads a ``.csd`` file in the core (line by line: a large scene's file
    is never in memory whole)."""
    what = "compiled scene description"
    if Path(path).is_dir():
        raise PortrayError(f"{path}: cannot read the {what}: it is a directory")
    try:
        # Resolved: relative source paths in it start from its real folder.
        return _core.read_csd_file(os.fspath(Path(path).resolve()), os.fspath(path))
    except FileNotFoundError:
        raise PortrayError(f"{path}: cannot read the {what}: no such file") from None
    except UnicodeDecodeError:
        # Rare: the bytes again, to name the line and the byte as ever.
        data = _read_bytes(Path(path), what)
        try:
            data.decode("utf-8")
        except UnicodeDecodeError as error:
            line = data.count(b"\n", 0, error.start) + 1
            raise CsdError(
                f"{path}:{line}: the {what} is not UTF-8 text (byte 0x{data[error.start]:02X})",
                file=str(path),
                line=line,
                problem="not UTF-8 text",
            ) from None
        raise PortrayError(f"{path}: cannot read the {what}: it changed while read") from None
    except OSError as error:
        raise PortrayError(f"{path}: cannot read the {what}: {error.strerror}") from None


def load(
    path: str | os.PathLike[str], *, frame: int | None = None, sequence: Sequence | None = None
) -> Scene:
    """Loads a scene from a ``.scn`` description or a compiled ``.csd``.

    Parameters
    ----------
    path
        A scene description (compiled afresh, nothing is written) or a
        ``.csd`` file (read as it is).
    frame
        For a description: the frame (from 1) to load, at its time under
        ``sequence`` or the scene's own ``sequence`` statement (see
        :func:`compile_frame`); by default frame 1. A ``.csd`` holds one
        time only, so it takes no frame.
    sequence
        With ``frame``: the frames, rate and shutter in place of the scene's own.

    Raises
    ------
    SceneError
        The description is malformed; the error names file, line, column.
    CsdError
        The ``.csd`` is malformed.

    Examples
    --------
    >>> scene = load("scenes/glass8.scn")  # doctest: +SKIP
    >>> scene.camera.position  # doctest: +SKIP
    (0.0, 1500.0, 4000.0)
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "pan.scn").write_text(
    ...     "sequence frames 3 rate 1\\ncamera at spline(0: (0, 0, 1000), 2: (200, 0, 1000))"
    ... )
    >>> [load(folder / "pan.scn", frame=frame).camera.position[0] for frame in (1, 2, 3)]
    [0.0, 100.0, 200.0]
    """
    from portray.scene.model import Scene

    is_csd = Path(path).suffix.lower() == ".csd"
    if frame is None and sequence is None:
        read = read_csd_file if is_csd else compile_file
        return Scene.from_dict(read(path).to_dict())
    if is_csd:
        raise PortrayError(f"{path}: a .csd holds one time only; load the .scn to choose a frame")
    compiled = compile_frame(path, 1 if frame is None else frame, sequence=sequence)
    return Scene.from_dict(compiled.scene.to_dict())


def loads(text: str, *, name: str = "<string>", directory: str | os.PathLike[str] = ".") -> Scene:
    """Compiles scene description text.

    Parameters
    ----------
    text
        The scene description.
    name
        How error messages name the text.
    directory
        Where relative ``include`` paths start.

    Examples
    --------
    >>> color = loads("object is dark grayish blue sphere at (0, 0, 0)").materials[0].color
    >>> [round(component, 6) for component in color.hsv]
    [0.666667, 0.3, 0.4]
    """
    from portray.scene.model import Scene

    compiled = _core.compile_text(text, name, os.fspath(Path(directory).resolve()))
    return Scene.from_dict(compiled.to_dict())


def _read_bytes(path: Path, what: str) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise PortrayError(f"{path}: cannot read the {what}: no such file") from None
    except OSError as error:
        raise PortrayError(f"{path}: cannot read the {what}: {error.strerror}") from None
