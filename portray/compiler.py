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
from dataclasses import dataclass
from pathlib import Path

from portray import _core
from portray.atomic import atomic_group
from portray.errors import PortrayError
from portray.scene.loader import checked_scene_path, compile_file, read_csd_file

CSD_MAGIC = "portray-csd"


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
    except (OSError, UnicodeDecodeError):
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
) -> CompileResult:
    """Compiles ``scene`` to ``output`` (default ``scene`` with ``.csd``) if stale.

    The ``.csd`` is written to a temporary file and renamed into place, so a
    failed compilation leaves any earlier ``.csd`` as it was.

    Raises
    ------
    SceneError
        The description is malformed; nothing is written.
    """
    scene = checked_scene_path(scene)
    csd = Path(output) if output is not None else csd_path_for(scene)
    target = _writable_csd_path(csd, scene)
    reason = "--force was given" if force else staleness(scene, target)
    if reason is None:
        return CompileResult(csd, compiled=False, reason=f"{csd} is up to date")
    compiled = compile_file(scene)
    _write_csd(compiled, target)
    return CompileResult(csd, compiled=True, reason=reason, scene=compiled)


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


def _write_csd(compiled: _core.CompiledScene, target: Path) -> None:
    """Writes ``compiled``'s ``.csd`` to ``target`` through the atomic
    writer: the core writes the text straight into the writer's temporary,
    so that a large scene's text (hundreds of megabytes) is never all in
    memory, and every byte is checked to have reached the file."""
    with atomic_group() as files, files.path(target) as temporary:
        try:
            written = compiled.write_csd(os.fspath(temporary), os.fspath(target.parent))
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
        if first.rstrip(b"\r\n") and not first.startswith(b"V " + CSD_MAGIC.encode()):
            raise PortrayError(
                f"{csd}: refusing to overwrite it: it exists and is not a compiled scene "
                "description (.csd)"
            )
    return target


def _read_head(csd: Path) -> list[str]:
    """The version, comment, source and include lines at the top of a
    ``.csd`` (the format puts S and I lines before all others)."""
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
