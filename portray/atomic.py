"""Writing files so that readers see all of a file or none of it: a failed
or interrupted write leaves nothing behind and any earlier file untouched."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from portray.errors import PortrayError


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same extension, so that format
    detection by extension works), renamed onto ``path`` when the block
    succeeds and removed when it fails."""
    directory = path.resolve().parent
    if not directory.is_dir():
        raise PortrayError(f"{path}: cannot write: the folder {directory} does not exist")
    try:
        descriptor, name = tempfile.mkstemp(
            prefix=f".{path.stem}.", suffix=path.suffix, dir=directory
        )
    except OSError as error:
        raise PortrayError(f"{path}: cannot write: {error.strerror}") from None
    os.close(descriptor)
    temporary = Path(name)
    try:
        yield temporary
        # mkstemp makes the file private; the result is an ordinary file
        # with the permissions the user's umask gives.
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except OSError as error:
        raise PortrayError(f"{path}: cannot write: {error.strerror}") from None
    finally:
        temporary.unlink(missing_ok=True)


def write_text_atomically(path: Path, text: str) -> None:
    """Writes UTF-8 text with LF line ends through :func:`atomic_path`."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8", newline="\n")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
