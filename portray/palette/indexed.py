"""An 8-bit picture with its colour table: what an 8-bit frame buffer with
a colour lookup table loads. On disk (``docs/image-files.md``) it is
``NAME.idx``, a one-plane LIBIMG file of indices, and ``NAME.clut``, 768
bytes: 256 entries of red, green, blue code values."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from portray.atomic import AtomicGroup, atomic_group, check_name, check_picture_name
from portray.libimg import ImageFileError, LibimgStream, encode_plane, plane_stream, read_plane

TABLE_ENTRIES = 256


@dataclass(frozen=True)
class IndexedImage:
    """``indices`` is ``(height, width)`` uint8; ``table`` is ``(256, 3)``
    uint8 device code values; ``used`` entries of it are meaningful."""

    indices: np.ndarray
    table: np.ndarray
    used: int

    def to_rgb(self) -> np.ndarray:
        """The ``(height, width, 3)`` code values the frame buffer shows."""
        result: np.ndarray = self.table[self.indices]
        return result


def table_of(colors: np.ndarray) -> np.ndarray:
    """A full 256-entry table beginning with ``colors``, the rest black."""
    table = np.zeros((TABLE_ENTRIES, 3), dtype=np.uint8)
    table[: len(colors)] = colors
    return table


def indexed_paths(name: str | Path) -> tuple[Path, Path]:
    """``NAME.idx`` and ``NAME.clut`` (a given .idx or .clut suffix is dropped)."""
    path = _picture_name(name)
    return path.with_name(path.name + ".idx"), path.with_name(path.name + ".clut")


def checked_indexed_paths(name: str | Path) -> tuple[Path, Path]:
    """The two files of a picture to write, once its own name passes
    :func:`portray.atomic.check_picture_name` (``.idx`` names no picture)."""
    check_picture_name(_picture_name(check_name(name)))
    return indexed_paths(name)


def _picture_name(name: str | Path) -> Path:
    path = Path(name)
    return path.with_suffix("") if path.suffix in (".idx", ".clut") else path


def write_indexed(
    name: str | Path,
    image: IndexedImage,
    run_length: bool = False,
    group: AtomicGroup | None = None,
) -> tuple[Path, Path]:
    """Writes both files; a failure leaves neither (with ``group``: none of
    its files)."""
    index_path, table_path = checked_indexed_paths(name)
    index_data = encode_plane(image.indices, run_length)
    table = np.asarray(image.table, dtype=np.uint8)
    if table.shape != (TABLE_ENTRIES, 3):
        raise ImageFileError(f"a colour table has 256 RGB entries, not shape {table.shape}")
    with atomic_group(group) as files:
        files.write_bytes(index_path, index_data)
        files.write_bytes(table_path, table.tobytes())
    return index_path, table_path


@contextmanager
def indexed_stream(
    name: str | Path,
    width: int,
    height: int,
    table: np.ndarray,
    run_length: bool = False,
    group: AtomicGroup | None = None,
) -> Iterator[LibimgStream]:
    """An indexed picture written as its indices come, a band of rows at a
    time (:meth:`portray.libimg.LibimgStream.write`), with its ``table``;
    both files land when the block ends, or neither does.

    >>> import tempfile
    >>> name = Path(tempfile.mkdtemp()) / "two"
    >>> with indexed_stream(name, 2, 2, table_of(np.array([[0, 0, 0], [255, 255, 255]]))) as s:
    ...     s.write(np.array([[0, 1]], np.uint8))
    ...     s.write(np.array([[1, 0]], np.uint8))
    >>> read_indexed(name).to_rgb()[..., 0].tolist()
    [[0, 255], [255, 0]]
    """
    index_path, table_path = checked_indexed_paths(name)
    table = np.asarray(table, dtype=np.uint8)
    if table.shape != (TABLE_ENTRIES, 3):
        raise ImageFileError(f"a colour table has 256 RGB entries, not shape {table.shape}")
    with atomic_group(group) as files:
        with plane_stream(index_path, width, height, run_length, files) as stream:
            yield stream
        files.write_bytes(table_path, table.tobytes())


def read_indexed(name: str | Path) -> IndexedImage:
    """Reads ``NAME.idx`` and ``NAME.clut``."""
    index_path, table_path = indexed_paths(name)
    indices, _ = read_plane(index_path)
    try:
        data = table_path.read_bytes()
    except OSError as error:
        raise ImageFileError(f"{table_path}: cannot read: {error.strerror}") from None
    if len(data) != TABLE_ENTRIES * 3:
        raise ImageFileError(
            f"{table_path}: a colour table is {TABLE_ENTRIES * 3} bytes, not {len(data)}"
        )
    table = np.frombuffer(data, dtype=np.uint8).reshape(TABLE_ENTRIES, 3).copy()
    return IndexedImage(indices, table, int(indices.max()) + 1)
