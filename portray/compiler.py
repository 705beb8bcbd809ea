"""PRCOMP: ``.scn`` to ``.csd``, and the freshness rule that decides when.

As in PORTRAY (report 6.2), every command that takes a scene description
compiles it only when its ``.csd`` is missing or older than the ``.scn`` or
any file the ``.scn`` includes; otherwise the ``.csd`` is reused.

:func:`compile_scene` compiles and writes the ``.csd``; :func:`compiled_scene`
gives the compiled scene the renderer takes, through the same rule
(``portray.load`` gives the Python scene model instead).
"""

from __future__ import annotations

import os
import stat
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from portray import _core
from portray.atomic import atomic_group
from portray.errors import PortrayError
from portray.scene.loader import (
    Sequence,
    checked_scene_path,
    compile_file,
    compile_frame,
    read_csd_file,
)

CSD_MAGIC = "portray-csd"

CsdForm = Literal["text", "binary"]
"""The two forms of a ``.csd`` (docs/csd-format.md): text, for people, and
binary, which loads at the speed of the disk."""

TEXT_MOST_PRIMITIVES = 100_000
"""The compiler writes the text form for scenes of at most this many
primitives (every shipped scene) and the binary form above, unless told
which (``portray compile --format``)."""


@dataclass(frozen=True)
class CompileResult:
    csd: Path
    """The compiled scene description."""
    compiled: bool
    """Whether it was (re)written now; ``False`` when it was fresh."""
    reason: str
    """Why it was or was not compiled, for the log."""
    scene: _core.CompiledScene | None = None
    """The scene just compiled, so that a caller need not read it back."""
    form: CsdForm | None = None
    """The form written, when it was written now."""

    @property
    def primitives(self) -> int | None:
        return None if self.scene is None else self.scene.primitive_count

    @property
    def objects(self) -> int | None:
        return None if self.scene is None else self.scene.object_count


def csd_path_for(scene: str | os.PathLike[str]) -> Path:
    """``thing.scn`` compiles to ``thing.csd`` beside it."""
    return Path(scene).with_suffix(".csd")


def staleness(scene: Path, csd: Path) -> str | None:
    """Why ``csd`` must be recompiled from ``scene``, or ``None`` if fresh."""
    try:
        status = csd.stat()
    except FileNotFoundError:
        return f"{csd} does not exist"
    except OSError as error:
        return f"{csd} cannot be read ({error.strerror})"
    if not stat.S_ISREG(status.st_mode):
        return f"{csd} is not a regular file"
    csd_time = status.st_mtime_ns
    try:
        head = _read_head(csd)
    except (OSError, UnicodeDecodeError, ValueError):
        return f"{csd} cannot be read"
    fields = head[0].split() if head else []
    if fields != ["V", CSD_MAGIC, str(_core.CSD_FORMAT_VERSION)]:
        return f"{csd} is not in format version {_core.CSD_FORMAT_VERSION}"
    directory = csd.resolve().parent
    sources = [directory / line[2:] for line in head if line.startswith("S ")]
    includes = [directory / line[2:] for line in head if line.startswith("I ")]
    if len(sources) != 1 or not _same_file(sources[0], scene):
        return f"{csd} was not compiled from {scene}"
    for dependency in [*sources, *includes]:
        try:
            if dependency.stat().st_mtime_ns > csd_time:
                return f"{dependency} is newer than {csd}"
        except FileNotFoundError:
            return f"{dependency}, which it includes, no longer exists"
    return None


def compile_scene(
    scene: str | os.PathLike[str],
    output: str | os.PathLike[str] | None = None,
    *,
    force: bool = False,
    form: CsdForm | None = None,
    frame: int | None = None,
    sequence: Sequence | None = None,
) -> CompileResult:
    """Compiles ``scene`` to ``output`` (default ``scene`` with ``.csd``) if stale.

    The ``.csd`` is written to a temporary file and renamed into place, so a
    failed compilation leaves any earlier ``.csd`` as it was.

    Parameters
    ----------
    scene
        The scene description (``.scn``).
    output
        Where to write; default beside ``scene``, with ``.csd``.
    force
        Compile even if the ``.csd`` is up to date.
    form
        ``"text"`` or ``"binary"``; by default text for scenes of at most
        :data:`TEXT_MOST_PRIMITIVES` primitives, binary above. A ``.csd``
        that is up to date but in the other form than the one asked is
        written again (``portray compile --format text`` shows a binary
        ``.csd`` as text).
    frame
        Compile that frame of an animated scene (from 1; docs/scene-language.md,
        "Time") to ``NAME.NNNN.csd`` beside it (or ``output``), by the same
        freshness rule.
    sequence
        With ``frame``: the frames, rate and shutter in place of the
        scene's own (the frame is then always compiled).

    Raises
    ------
    SceneError
        The description is malformed; nothing is written.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "ball.scn").write_text("object is red sphere at (0, 0, 0)")
    >>> compile_scene(folder / "ball.scn").form
    'text'
    >>> result = compile_scene(folder / "ball.scn", form="binary")
    >>> result.form, result.reason
    ('binary', '... is text, the binary form was asked')
    >>> csd_form(result.csd)
    'binary'
    >>> _ = (folder / "roll.scn").write_text(
    ...     "sequence frames 24 rate 24\\nobject is sphere at (expr(100 * t), 0, 0)"
    ... )
    >>> compile_scene(folder / "roll.scn", frame=13).csd.name
    'roll.0013.csd'
    >>> compile_scene(folder / "roll.scn", frame=13).reason
    '... is up to date'
    """
    if frame is not None:
        return _compile_frame(scene, output, frame=frame, sequence=sequence, form=form, force=force)
    scene = checked_scene_path(scene)
    csd = Path(output) if output is not None else csd_path_for(scene)
    target = _writable_csd_path(csd, scene)
    reason = "--force was given" if force else staleness(scene, target)
    if reason is None and form is not None and csd_form(target) != form:
        reason = f"{csd} is {csd_form(target)}, the {form} form was asked"
    if reason is None:
        return CompileResult(csd, compiled=False, reason=f"{csd} is up to date")
    compiled = compile_file(scene)
    if form is None:
        form = "text" if compiled.primitive_count <= TEXT_MOST_PRIMITIVES else "binary"
    _write_csd(compiled, target, binary=form == "binary")
    return CompileResult(csd, compiled=True, reason=reason, scene=compiled, form=form)


def csd_path_for_frame(scene: str | os.PathLike[str], frame: int) -> Path:
    """The ``.csd`` of frame ``frame`` of ``scene``, beside it: ``ball.scn``'s
    frame 5 is ``ball.0005.csd``."""
    return Path(scene).with_suffix(f".{frame:04d}.csd")


def _compile_frame(
    scene: str | os.PathLike[str],
    output: str | os.PathLike[str] | None,
    *,
    frame: int,
    sequence: Sequence | None,
    form: CsdForm | None,
    force: bool,
) -> CompileResult:
    """:func:`compile_scene` of one frame.

    The frame's own ``.csd`` (``NAME.NNNN.csd``, whose name says the frame)
    follows the freshness rule of the plain ``.csd``: rewritten only when
    missing or older than the ``.scn`` or a file it includes. Written
    elsewhere (``output``), or under ``sequence`` (the command line's,
    which no file records), it is always compiled; a frame ``.csd``
    written under ``sequence`` is then dated to the epoch, so that the
    next compile without one rewrites it rather than reuse a frame at
    another time."""
    path = checked_scene_path(scene)
    default = csd_path_for_frame(path, frame)
    csd = Path(output) if output is not None else default
    target = _writable_csd_path(csd, path)
    if output is not None:
        reason = f"frame {frame} was asked, to {csd}"
    elif sequence is not None:
        reason = "the sequence was given"
    else:
        stale = "--force was given" if force else staleness(path, target)
        if stale is None and form is not None and csd_form(target) != form:
            stale = f"{csd} is {csd_form(target)}, the {form} form was asked"
        if stale is None:
            return CompileResult(csd, compiled=False, reason=f"{csd} is up to date")
        reason = stale
    compiled = compile_frame(path, frame, sequence=sequence).scene
    if form is None:
        form = "text" if compiled.primitive_count <= TEXT_MOST_PRIMITIVES else "binary"
    _write_csd(compiled, target, binary=form == "binary")
    if sequence is not None and output is None:
        os.utime(target, ns=(0, 0))
    return CompileResult(csd, compiled=True, reason=reason, scene=compiled, form=form)


def csd_form(csd: str | os.PathLike[str]) -> CsdForm:
    """Which form the ``.csd`` at ``csd`` is in, by its first bytes (the
    binary form's magic, or anything else: text).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "ball.scn").write_text("object is red sphere at (0, 0, 0)")
    >>> csd_form(compile_scene(folder / "ball.scn").csd)
    'text'
    """
    with open(csd, "rb") as handle:
        first = handle.read(len(_core.CSD_BINARY_MAGIC))
    return "binary" if first == _core.CSD_BINARY_MAGIC else "text"


def compiled_scene(path: str | os.PathLike[str]) -> _core.CompiledScene:
    """The compiled scene the renderer takes, of a ``.scn`` (compiled and its
    ``.csd`` written first when stale, by :func:`compile_scene`) or a ``.csd``.

    Raises
    ------
    SceneError
        The description is malformed; nothing is written.
    CsdError
        The ``.csd`` is malformed.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "ball.scn").write_text("object is red sphere at (0, 0, 0)")
    >>> compiled_scene(folder / "ball.scn").object_count
    1
    >>> compiled_scene(folder / "ball.csd").primitive_count  # written beside it
    1
    """
    if Path(path).suffix.lower() == ".csd":
        return read_csd_file(path)
    result = compile_scene(path)
    return result.scene if result.scene is not None else read_csd_file(result.csd)


def _write_csd(compiled: _core.CompiledScene, target: Path, *, binary: bool = False) -> None:
    """Writes ``compiled``'s ``.csd`` (text, or ``binary``) to ``target``
    through the atomic writer: the core writes straight into the writer's
    temporary, so that a large scene's text (hundreds of megabytes) is never
    all in memory, and every byte is checked to have reached the file."""
    with atomic_group() as files, files.path(target) as temporary:
        try:
            written = compiled.write_csd(
                os.fspath(temporary), os.fspath(target.parent), binary=binary
            )
            size = temporary.stat().st_size
        except OSError as error:
            raise files.failure(target, error.strerror or str(error)) from None
        if size != written:
            raise files.failure(target, f"{size} of {written} bytes reached the disk")


def _writable_csd_path(csd: Path, scene: Path) -> Path:
    """Where to write: through symbolic links to their target, and never
    over a file that is not a compiled scene description."""
    try:
        target = Path(os.path.realpath(csd))
    except (OSError, RuntimeError) as error:
        raise PortrayError(f"{csd}: cannot follow the path: {error}") from None
    if target == Path(os.path.realpath(scene)):
        raise PortrayError(f"{csd}: the output would overwrite the scene description itself")
    if target.exists():
        if not target.is_file():
            raise PortrayError(f"{csd}: cannot write there: it is not a regular file")
        with target.open("rb") as handle:
            first = handle.readline(64)
        binary = first.startswith(_core.CSD_BINARY_MAGIC[:14])
        if (
            first.rstrip(b"\r\n")
            and not first.startswith(b"V " + CSD_MAGIC.encode())
            and not binary
        ):
            raise PortrayError(
                f"{csd}: refusing to overwrite it: it exists and is not a compiled scene "
                "description (.csd)"
            )
    return target


def _read_head(csd: Path) -> list[str]:
    """The version, comment, source and include lines at the top of a
    ``.csd`` (the format puts S and I lines before all others); of a binary
    ``.csd``, the lines its header and paths say."""
    if csd_form(csd) == "binary":
        return _read_binary_head(csd)
    head: list[str] = []
    with csd.open(encoding="utf-8", newline="\n") as handle:
        while True:
            line = handle.readline(1 << 16)
            if not line:
                break
            line = line.rstrip("\r\n")
            if not line.strip():
                continue
            if line[0] not in "VS#I":
                break
            head.append(line)
    return head


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or os.path.samefile(a, b)
    except OSError:
        return False


def _read_binary_head(csd: Path) -> list[str]:
    """The text's head lines of a binary ``.csd``: its version and paths
    (docs/csd-format.md, "The binary form": the header is 64 bytes, the
    paths follow). Raises ``ValueError`` where the header is cut short or
    its paths do not fit in it."""
    with csd.open("rb") as handle:
        header = handle.read(64)
        if len(header) < 64:
            raise ValueError(f"{csd}: the binary header is cut short")
        version, _flags, path_bytes = struct.unpack_from("<IIQ", header, 16)
        head = [f"V {CSD_MAGIC} {version}"]
        if path_bytes > 1 << 20:
            raise ValueError(f"{csd}: {path_bytes} bytes of paths, more than 1 MiB")
        paths = handle.read(path_bytes)
    if len(paths) != path_bytes:
        raise ValueError(f"{csd}: the paths are cut short")
    at = 0
    while at + 8 <= len(paths):
        kind, length = struct.unpack_from("<II", paths, at)
        text = paths[at + 8 : at + 8 + length].decode("utf-8")
        head.append(("S " if kind == 0 else "I ") + text)
        at += (8 + length + 7) // 8 * 8
    return head
