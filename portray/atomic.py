"""The one way portray writes files: readers see all of a file or none of
it, and a group of files lands all together or not at all.

Each file is written to a temporary beside its destination (the same
folder, so that the final rename stays on one file system), flushed and
fsynced, checked (every byte written; callers that let a library write a
file check it by reading it back), and only then renamed onto the
destination; the folder is fsynced after. A failure anywhere, or an
interrupt, removes every temporary and leaves the destinations as they
were. ``docs/image-files.md`` ("Output names") gives the naming rules that
:func:`check_name` and :func:`check_writable` enforce.
"""

from __future__ import annotations

import errno
import os
import secrets
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from portray.errors import PortrayError

# A temporary's name is ".STEM.portray-RANDOM.EXT": the extension kept so
# that libraries choosing the format by name still can, the stem cut so
# that a long destination name still leaves room for the rest.
_STEM_KEPT = 64
_SUFFIX_KEPT = 16
# After a library's failed write, this much more (16 times) is tried, to
# learn the file system's reason: past the room left in the last block.
_PROBE = 1 << 16


class WriteError(PortrayError):
    """An output that cannot be written; the message names the file and why."""


def check_name(path: str | os.PathLike[str]) -> Path:
    """``path`` as a :class:`Path`, or a :class:`WriteError` if its last
    part cannot name a file: empty, ``.`` or ``..``, a folder (a trailing
    slash), a NUL byte, a name ending in a dot, or a name with nothing before
    its extension (``.exr``, ``.red``: not a picture named ``.exr``)."""
    text = os.fspath(path)
    if "\0" in text:
        raise WriteError(f"{text!r}: cannot write: a file name cannot hold a NUL byte")
    if text.endswith(("/", os.sep)) and text.strip("/" + os.sep):
        raise WriteError(f"{text}: cannot write: the name ends with a slash, so it is a folder")
    # As typed: pathlib would read "x/." as "x".
    name = os.path.basename(text)
    if name in ("", ".", ".."):
        raise WriteError(f"{text!r}: cannot write: give the name of a file to write")
    if name.endswith("."):
        raise WriteError(f"{text}: cannot write: the name {name!r} ends with a dot")
    stem = name.rsplit(".", 1)[0] if "." in name else name
    if not stem.strip("."):
        raise WriteError(
            f"{text}: cannot write: the name {name!r} has nothing before its extension; "
            f"name the file, e.g. picture{name}"
        )
    return Path(text)


def check_picture_name(path: str | os.PathLike[str]) -> Path:
    """A name for a picture of several files (``NAME.red``, ``NAME.idx``...):
    :func:`check_name`, and not the name of an existing folder, device, FIFO
    or socket (``-o /dev/full`` would otherwise make ``/dev/full.red``)."""
    name = check_name(path)
    try:
        mode = os.stat(name).st_mode
    except (OSError, ValueError):
        return name
    if not stat.S_ISREG(mode):
        raise WriteError(
            f"{name}: cannot write a picture of this name: it is {_kind(mode)}; "
            "give the name of the picture to write"
        )
    return name


def check_writable(path: str | os.PathLike[str]) -> Path:
    """The check before long work: ``path`` is a usable name (:func:`check_name`),
    it is not (and does not lead through symbolic links to) a folder, device,
    FIFO or socket, and its folder exists and takes a new file (one is
    created there and removed). Returns the file that will be written: the
    target of any symbolic link."""
    destination = check_name(path)
    target = _target(destination)
    descriptor, name = _temporary(destination, target)
    os.close(descriptor)
    os.unlink(name)
    return target


def check_folder(folder: str | os.PathLike[str]) -> None:
    """The check before long work that writes into ``folder``, which may not
    exist yet: it is a folder, or the nearest folder above it that exists
    takes a new file."""
    text = os.fspath(folder)
    if text == "" or "\0" in text:
        raise WriteError(f"{text!r}: cannot write: give the name of a folder")
    path = Path(os.path.abspath(text))
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise WriteError(f"{folder}: cannot make the folder: {existing} is not a folder")
    try:
        descriptor, name = tempfile.mkstemp(prefix=".portray-", dir=existing)
    except OSError as error:
        raise WriteError(f"{folder}: cannot write there: {_cause(error)}") from None
    os.close(descriptor)
    os.unlink(name)


@dataclass
class _Staged:
    destination: Path  # as the caller named it, for messages
    target: Path  # the file renamed onto: symbolic links followed
    temporary: Path
    ready: bool = False


class AtomicGroup:
    """Files staged beside their destinations and put in place together by
    :meth:`commit`; made by :func:`atomic_group`."""

    def __init__(self) -> None:
        self._staged: list[_Staged] = []

    @contextmanager
    def path(self, path: str | os.PathLike[str]) -> Iterator[Path]:
        """An empty temporary for a library to write by name; when the
        block ends it is fsynced. The caller checks what the library wrote
        (read it back) inside the block."""
        staged, descriptor = self._stage(path)
        os.close(descriptor)
        yield staged.temporary
        self._sync(staged)

    def write_bytes(self, path: str | os.PathLike[str], data: bytes) -> None:
        """Stages ``data``: every byte written, fsynced, its size checked."""
        staged, descriptor = self._stage(path)
        try:
            view = memoryview(data)
            while view:
                written = os.write(descriptor, view)
                if written <= 0:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                view = view[written:]
            os.fsync(descriptor)
            size = os.fstat(descriptor).st_size
        except OSError as error:
            raise WriteError(f"{staged.destination}: cannot write: {_cause(error)}") from None
        finally:
            os.close(descriptor)
        if size != len(data):
            raise WriteError(
                f"{staged.destination}: cannot write: {size} of {len(data)} bytes reached the disk"
            )
        staged.ready = True

    @contextmanager
    def stream(self, path: str | os.PathLike[str]) -> Iterator[StagedFile]:
        """A temporary to write in pieces (:class:`StagedFile`), for a file
        too big to hold whole; when the block ends it is fsynced and its
        size checked against what was written. A block that raises leaves
        the file unfinished: the group will not commit it."""
        staged, descriptor = self._stage(path)
        sink = StagedFile(staged.destination, descriptor)
        try:
            yield sink
            sink.finish()
        finally:
            os.close(descriptor)
        staged.ready = True

    def write_text(self, path: str | os.PathLike[str], text: str) -> None:
        """Stages UTF-8 text with LF line ends."""
        self.write_bytes(path, text.encode("utf-8"))

    def failure(self, path: str | os.PathLike[str], problem: str) -> WriteError:
        """The error for a staged file a library failed to write: the cause
        the file system gives for a further byte (a full disk, a file-size
        limit) when there is one, else ``problem``."""
        staged = self._find(Path(path))
        cause = _refusal(staged.temporary) if staged is not None else None
        return WriteError(f"{path}: cannot write: {cause or problem}")

    def commit(self) -> None:
        """Renames every staged file onto its destination. If one rename
        fails, those already made are undone (the earlier files come back
        from hard links kept for the purpose), so the destinations end as
        they began; only a crash between two renames can leave a mixture."""
        staged = self._staged
        unready = [item.destination for item in staged if not item.ready]
        if unready:
            raise RuntimeError(f"portray.atomic: {unready} staged but never finished")
        backups: list[Path | None] = []
        done: list[_Staged] = []
        try:
            for item in staged if len(staged) > 1 else []:
                backups.append(_keep(item.target))
            for item in staged:
                _rename(item)
                done.append(item)
        except BaseException:
            _undo(done, backups)
            raise
        finally:
            for backup in backups:
                if backup is not None:
                    backup.unlink(missing_ok=True)
        for folder in dict.fromkeys(item.target.parent for item in staged):
            _sync_folder(folder)

    def discard(self) -> None:
        """Removes every temporary; the destinations are not touched."""
        for item in self._staged:
            item.temporary.unlink(missing_ok=True)

    def _stage(self, path: str | os.PathLike[str]) -> tuple[_Staged, int]:
        destination = check_name(path)
        target = _target(destination)
        for item in self._staged:
            if item.target == target:
                raise WriteError(
                    f"{destination}: cannot write: it is the same file as {item.destination}"
                )
        descriptor, name = _temporary(destination, target)
        staged = _Staged(destination, target, Path(name))
        self._staged.append(staged)
        return staged, descriptor

    def _sync(self, staged: _Staged) -> None:
        try:
            descriptor = os.open(staged.temporary, os.O_RDONLY)
            try:
                os.fsync(descriptor)
                mode = os.fstat(descriptor).st_mode
            finally:
                os.close(descriptor)
        except OSError as error:
            raise WriteError(f"{staged.destination}: cannot write: {_cause(error)}") from None
        if not stat.S_ISREG(mode):
            raise WriteError(f"{staged.destination}: cannot write: the file was replaced")
        staged.ready = True

    def _find(self, path: Path) -> _Staged | None:
        return next((item for item in self._staged if item.destination == path), None)


class StagedFile:
    """A staged temporary written in pieces (:meth:`AtomicGroup.stream`):
    every byte written, checked as :meth:`AtomicGroup.write_bytes` checks
    a whole file's.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> with atomic_group() as files, files.stream(folder / "counted.txt") as file:
    ...     file.write(b"..., two, three")
    ...     file.write_at(0, b"one")
    >>> (folder / "counted.txt").read_bytes()
    b'one, two, three'
    """

    def __init__(self, destination: Path, descriptor: int) -> None:
        self._destination = destination
        self._descriptor = descriptor
        self._end = 0  # the size the file must have: its furthest byte written

    @property
    def size(self) -> int:
        """The bytes written so far (to the furthest one)."""
        return self._end

    def write(self, data: bytes | memoryview) -> None:
        """Appends ``data`` after the furthest byte written so far."""
        self._write(self._end, data)

    def write_at(self, offset: int, data: bytes | memoryview) -> None:
        """Writes ``data`` at ``offset`` (a header finished last)."""
        self._write(offset, data)

    def _write(self, offset: int, data: bytes | memoryview) -> None:
        view = memoryview(data).cast("B")
        position = offset
        try:
            while view:
                written = os.pwrite(self._descriptor, view, position)
                if written <= 0:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                view, position = view[written:], position + written
        except OSError as error:
            raise WriteError(f"{self._destination}: cannot write: {_cause(error)}") from None
        self._end = max(self._end, position)

    def finish(self) -> None:
        """Fsyncs the file and checks that its size is what was written."""
        try:
            os.fsync(self._descriptor)
            size = os.fstat(self._descriptor).st_size
        except OSError as error:
            raise WriteError(f"{self._destination}: cannot write: {_cause(error)}") from None
        if size != self._end:
            raise WriteError(
                f"{self._destination}: cannot write: {size} of {self._end} bytes reached the disk"
            )


@contextmanager
def atomic_group(group: AtomicGroup | None = None) -> Iterator[AtomicGroup]:
    """A group of outputs: committed when the block ends, discarded (no
    temporary left, no destination changed) when it raises or is
    interrupted. Given ``group``, the block joins it instead, and that
    group's own block commits or discards."""
    if group is not None:
        yield group
        return
    own = AtomicGroup()
    try:
        yield own
        own.commit()
    finally:
        own.discard()


def write_bytes_atomically(path: Path, data: bytes, group: AtomicGroup | None = None) -> None:
    """Writes ``data`` to ``path`` through the writer (alone, or in ``group``)."""
    with atomic_group(group) as files:
        files.write_bytes(path, data)


def write_text_atomically(path: Path, text: str, group: AtomicGroup | None = None) -> None:
    """Writes UTF-8 text with LF line ends through the writer."""
    with atomic_group(group) as files:
        files.write_text(path, text)


def _target(destination: Path) -> Path:
    """Where ``destination`` leads, refused unless it is a regular file or
    nothing yet, in a folder that exists."""
    target = Path(os.path.realpath(destination))
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:
        raise WriteError(f"{destination}: cannot write: {_cause(error)}") from None
    if mode is not None and not stat.S_ISREG(mode):
        leads = (
            f"it leads to {target}, which is"
            if str(target) != os.path.abspath(destination)
            else "it is"
        )
        raise WriteError(
            f"{destination}: cannot write there: {leads} {_kind(mode)}, not a regular file"
        )
    folder = target.parent
    if not folder.is_dir():
        problem = "is not a folder" if folder.exists() else "does not exist"
        raise WriteError(f"{destination}: cannot write: the folder {folder} {problem}")
    return target


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "a special file"


def _temporary(destination: Path, target: Path) -> tuple[int, str]:
    suffix = target.suffix if len(target.suffix) <= _SUFFIX_KEPT else ""
    stem = target.name[: len(target.name) - len(suffix)][:_STEM_KEPT]
    try:
        return tempfile.mkstemp(prefix=f".{stem}.portray-", suffix=suffix, dir=target.parent)
    except OSError as error:
        raise WriteError(f"{destination}: cannot write: {_cause(error)}") from None


def _keep(target: Path) -> Path | None:
    """A hard link to the file at ``target`` (if any), to restore it should
    a later rename of the group fail; None where there is nothing to keep or
    the file system has no hard links (then an undo removes the new file)."""
    if not target.is_file():
        return None
    for _ in range(8):
        backup = target.with_name(f".{target.name[:_STEM_KEPT]}.portray-{secrets.token_hex(4)}")
        try:
            os.link(target, backup)
            return backup
        except FileExistsError:
            continue
        except OSError:
            return None
    return None


def _rename(item: _Staged) -> None:
    try:
        # mkstemp makes the file private; the result is an ordinary file
        # with the permissions the user's umask gives.
        os.chmod(item.temporary, 0o666 & ~_umask())
        os.replace(item.temporary, item.target)
    except OSError as error:
        raise WriteError(f"{item.destination}: cannot write: {_cause(error)}") from None


def _undo(done: list[_Staged], backups: list[Path | None]) -> None:
    kept = dict(zip((item.target for item in done), backups, strict=False))
    for item in reversed(done):
        backup = kept.get(item.target)
        try:
            if backup is not None:
                os.replace(backup, item.target)
            else:
                item.target.unlink(missing_ok=True)
        except OSError:
            pass


def _sync_folder(folder: Path) -> None:
    """Makes the renames durable, as far as the folder allows. Best effort:
    the new files are in place by now, and an error here (a file system that
    cannot sync a folder) must not report as failed a write that is done."""
    try:
        descriptor = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


def _refusal(temporary: Path) -> str | None:
    """Why the file system refuses more of ``temporary``, if it does: up to
    a mebibyte more is tried, past any room left in the file's last block."""
    try:
        descriptor = os.open(temporary, os.O_WRONLY | os.O_APPEND)
    except OSError as error:
        return _cause(error)
    try:
        for _ in range(16):
            os.write(descriptor, bytes(_PROBE))
    except OSError as error:
        return _cause(error)
    finally:
        os.close(descriptor)
    return None


def _cause(error: OSError) -> str:
    return error.strerror or (os.strerror(error.errno) if error.errno else str(error))


_UMASK: list[int] = []


def _umask() -> int:
    # Read once: setting and restoring it would briefly expose umask 0 to
    # any other thread creating files.
    if not _UMASK:
        mask = os.umask(0)
        os.umask(mask)
        _UMASK.append(mask)
    return _UMASK[0]
