"""PRCOMP: ``.scn`` to ``.csd``, and the freshness rule that decides when.

As in PORTRAY (report 6.2), every command that takes a scene description
compiles it only when its ``.csd`` is missing or older than the ``.scn`` or
any file the ``.scn`` includes; otherwise the ``.csd`` is reused.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from portray import _core
from portray.errors import PortrayError
from portray.scene.loader import compiled_from_file

CSD_MAGIC = "portray-csd"


@dataclass(frozen=True)
class CompileResult:
    csd: Path
    """The compiled scene description."""
    compiled: bool
    """Whether it was (re)written now; ``False`` when it was fresh."""
    reason: str
    """Why it was or was not compiled, for the log."""
    primitives: int | None = None
    objects: int | None = None


def csd_path_for(scene: str | os.PathLike[str]) -> Path:
    """``thing.scn`` compiles to ``thing.csd`` beside it."""
    return Path(scene).with_suffix(".csd")


def staleness(scene: Path, csd: Path) -> str | None:
    """Why ``csd`` must be recompiled from ``scene``, or ``None`` if fresh."""
    try:
        csd_time = csd.stat().st_mtime_ns
    except FileNotFoundError:
        return f"{csd} does not exist"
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
    scene = Path(scene)
    csd = Path(output) if output is not None else csd_path_for(scene)
    if csd.resolve() == scene.resolve():
        raise PortrayError(f"{csd}: the output would overwrite the scene description itself")
    reason = "--force was given" if force else staleness(scene, csd)
    if reason is None:
        return CompileResult(csd, compiled=False, reason=f"{csd} is up to date")
    compiled = compiled_from_file(scene)
    directory = csd.resolve().parent
    text = compiled.to_csd(os.fspath(directory))
    write_atomically(csd, text)
    return CompileResult(
        csd,
        compiled=True,
        reason=reason,
        primitives=compiled.primitive_count,
        objects=len(compiled.structures()),
    )


def write_atomically(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` so that readers see all of it or none."""
    directory = path.resolve().parent
    try:
        descriptor, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=directory)
    except OSError as error:
        raise PortrayError(f"{path}: cannot write: {error.strerror}") from None
    try:
        with os.fdopen(descriptor, "w", encoding="ascii", newline="\n") as handle:
            handle.write(text)
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except BaseException as error:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise PortrayError(f"{path}: cannot write: {error.strerror}") from None
        raise


def _umask() -> int:
    # mkstemp creates files readable by the owner only; a .csd is an
    # ordinary file and gets the permissions the user's umask gives.
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _read_head(csd: Path) -> list[str]:
    """The version, comment, source and include lines at the top of a ``.csd``."""
    head: list[str] = []
    with csd.open(encoding="ascii", newline="\n") as handle:
        for line in handle:
            line = line.rstrip("\n")
            if not line or line[0] not in "VS#I":
                break
            head.append(line)
    return head


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or os.path.samefile(a, b)
    except OSError:
        return False
