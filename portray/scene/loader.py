"""Reading scenes into the Python scene model (:func:`load`, :func:`loads`),
and the checks and readers of scene files that the compiler shares.

A scene comes three ways: ``portray.compile_scene`` writes the ``.csd``;
``portray.compiled_scene`` gives the core's compiled scene, which the
renderer takes; :func:`load` and :func:`loads`, here, give the Python model
(:class:`~portray.scene.model.Scene`) and write nothing.
"""

from __future__ import annotations

import os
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


def load(path: str | os.PathLike[str]) -> Scene:
    """Loads a scene from a ``.scn`` description or a compiled ``.csd``.

    Parameters
    ----------
    path
        A scene description (compiled afresh, nothing is written) or a
        ``.csd`` file (read as it is).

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
    """
    from portray.scene.model import Scene

    read = read_csd_file if Path(path).suffix.lower() == ".csd" else compile_file
    return Scene.from_dict(read(path).to_dict())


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
