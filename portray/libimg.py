"""PORTRAY's own image files (LIBIMG, report section 2.3): a picture
``thing`` is three files ``thing.red``, ``thing.grn`` and ``thing.blu``,
one 8-bit plane each, row-major from the top left.

Two forms, described byte by byte in ``docs/image-files.md``:

* expanded: the plane's bytes and nothing else, so the image is square and
  its side is the square root of the file size;
* run-length: a 20-byte header (magic ``PRLE``, version, width, height,
  CRC-32 of the plane) and rows coded with PackBits-style packets, which
  also allows non-square images.

Readers tell the forms apart by the header. Every write goes through
:mod:`portray.atomic`: the three files land together or not at all.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import numpy as np

from portray.atomic import (
    AtomicGroup,
    StagedFile,
    atomic_group,
    check_name,
    check_picture_name,
)
from portray.errors import PortrayError

CHANNEL_SUFFIXES = (".red", ".grn", ".blu")
MAGIC = b"PRLE"
VERSION = 1
HEADER = struct.Struct("<4sB3xIII")
LARGEST_SIDE = 65536


class ImageFileError(PortrayError, ValueError):
    """A LIBIMG file that is missing, damaged or inconsistent."""


def libimg_stem(path: str | Path) -> Path:
    """The picture name of ``thing``, ``thing.red``, ``thing.grn`` or ``thing.blu``."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in CHANNEL_SUFFIXES else path


def channel_paths(stem: str | Path) -> tuple[Path, Path, Path]:
    """``stem.red``, ``stem.grn``, ``stem.blu``."""
    stem = libimg_stem(stem)
    red, green, blue = (stem.with_name(stem.name + suffix) for suffix in CHANNEL_SUFFIXES)
    return red, green, blue


def encode_plane(plane: np.ndarray, run_length: bool) -> bytes:
    """The bytes of one channel file for a ``(height, width)`` uint8 plane."""
    plane = _checked_plane(plane)
    height, width = plane.shape
    _check_form(width, height, run_length)
    data = plane.tobytes()
    if not run_length:
        return data
    return _header(width, height, zlib.crc32(data)) + _encoded_rows(data, width)


def _check_form(width: int, height: int, run_length: bool) -> None:
    if not run_length and height != width:
        raise ImageFileError(
            f"the expanded form holds square images only, not {width}x{height}: "
            "use the run-length form"
        )


def _header(width: int, height: int, crc: int) -> bytes:
    return HEADER.pack(MAGIC, VERSION, width, height, crc)


def _encoded_rows(data: bytes, width: int) -> bytes:
    from portray import _core

    # Each row is coded alone: rows coded in bands join into the same bytes.
    return _core.rle_encode(data, width)


def decode_plane(data: bytes, where: str) -> tuple[np.ndarray, bool]:
    """A plane and whether it was run-length coded, from a file's bytes."""
    if data[: len(MAGIC)] == MAGIC:
        return _decode_run_length(data, where), True
    side = math.isqrt(len(data))
    if len(data) == 0 or side * side != len(data):
        raise ImageFileError(
            f"{where}: {len(data)} bytes is neither a run-length file (no PRLE header) nor a "
            "square expanded image (its size must be a square number of bytes)"
        )
    return np.frombuffer(data, dtype=np.uint8).reshape(side, side).copy(), False


def _decode_run_length(data: bytes, where: str) -> np.ndarray:
    if len(data) < HEADER.size:
        raise ImageFileError(f"{where}: the run-length header is cut short ({len(data)} bytes)")
    _, version, width, height, crc = HEADER.unpack_from(data)
    if version != VERSION or data[5:8] != b"\0\0\0":
        raise ImageFileError(
            f"{where}: run-length version {version} with flags {data[5:8].hex()}: "
            f"this portray reads version {VERSION}"
        )
    if not (1 <= width <= LARGEST_SIDE and 1 <= height <= LARGEST_SIDE):
        raise ImageFileError(f"{where}: the header gives an image of {width}x{height} pixels")
    from portray import _core

    try:
        pixels = _core.rle_decode(data[HEADER.size :], width, height)
    except ValueError as error:
        raise ImageFileError(f"{where}: damaged run-length data: {error}") from None
    if zlib.crc32(pixels) != crc:
        raise ImageFileError(
            f"{where}: the pixels do not match the header's CRC-32: the file is corrupt"
        )
    plane: np.ndarray = np.frombuffer(pixels, dtype=np.uint8).reshape(height, width).copy()
    return plane


def read_plane(path: Path) -> tuple[np.ndarray, bool]:
    """One channel (or index) file: the plane and whether it was run-length."""
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ImageFileError(f"{path}: cannot read: {error.strerror}") from None
    return decode_plane(data, str(path))


def write_plane(
    path: Path, plane: np.ndarray, run_length: bool, group: AtomicGroup | None = None
) -> None:
    """Writes one channel (or index) file, alone or as one file of ``group``."""
    data = encode_plane(plane, run_length)
    with atomic_group(group) as files:
        files.write_bytes(path, data)


def read_libimg(stem: str | Path) -> np.ndarray:
    """The ``(height, width, 3)`` uint8 picture of ``stem.red/.grn/.blu``."""
    planes = []
    for path in channel_paths(stem):
        if not path.exists():
            raise ImageFileError(f"{path}: no such file (a LIBIMG picture is three files)")
        planes.append((path, read_plane(path)[0]))
    shapes = {plane.shape for _, plane in planes}
    if len(shapes) != 1:
        sizes = ", ".join(f"{path.name} {p.shape[1]}x{p.shape[0]}" for path, p in planes)
        raise ImageFileError(f"{libimg_stem(stem)}: the channel files do not match: {sizes}")
    return np.stack([plane for _, plane in planes], axis=-1)


def write_libimg(
    stem: str | Path,
    rgb: np.ndarray,
    run_length: bool = False,
    group: AtomicGroup | None = None,
) -> tuple[Path, ...]:
    """Writes ``(height, width, 3)`` uint8 as the three channel files; all
    three appear together or none does (with ``group``: with its files)."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ImageFileError(f"expected (height, width, 3) pixels, not shape {rgb.shape}")
    checked_channel_paths(stem)
    for channel in range(3):
        _checked_plane(rgb[..., channel])
    height, width, _ = rgb.shape
    with libimg_stream(stem, width, height, run_length, group) as stream:
        stream.write(rgb)
    return stream.paths


class LibimgStream:
    """A LIBIMG picture being written from the top, a band of whole rows
    at a time, into its channel files, a plane each (made by
    :func:`libimg_stream`, or :func:`plane_stream` for one plane)."""

    def __init__(
        self,
        paths: tuple[Path, ...],
        sinks: list[StagedFile],
        width: int,
        height: int,
        run_length: bool,
    ) -> None:
        self.paths = paths
        self._sinks = sinks
        self.width, self.height = width, height
        self.run_length = run_length
        self.rows_written = 0
        # Each plane's CRC-32 so far: the run-length header's, written last.
        self._crcs = [0] * len(sinks)

    def write(self, pixels: np.ndarray) -> None:
        """Writes the next ``(rows, width, planes)`` uint8 pixels (for one
        plane, ``(rows, width)`` too)."""
        pixels = np.asarray(pixels)
        if len(self._sinks) == 1 and pixels.ndim == 2:
            pixels = pixels[..., None]
        planes = len(self._sinks)
        if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[1:] != (self.width, planes):
            what = "RGB pixels" if planes == 3 else f"pixels of {planes} plane(s)"
            raise ImageFileError(
                f"expected rows of {self.width} uint8 {what}, not {pixels.dtype} of shape "
                f"{pixels.shape}"
            )
        if self.rows_written + pixels.shape[0] > self.height:
            raise ImageFileError(f"more than the picture's {self.height} rows written")
        for channel, sink in enumerate(self._sinks):
            data = np.ascontiguousarray(pixels[..., channel]).tobytes()
            if self.run_length:
                self._crcs[channel] = zlib.crc32(data, self._crcs[channel])
                sink.write(_encoded_rows(data, self.width))
            else:
                sink.write(data)
        self.rows_written += pixels.shape[0]

    def finish(self) -> None:
        """Checks that every row came and writes the run-length headers."""
        if self.rows_written != self.height:
            raise ImageFileError(f"{self.rows_written} of the picture's {self.height} rows written")
        if self.run_length:
            for sink, crc in zip(self._sinks, self._crcs, strict=True):
                sink.write_at(0, _header(self.width, self.height, crc))


@contextmanager
def libimg_stream(
    stem: str | Path,
    width: int,
    height: int,
    run_length: bool = False,
    group: AtomicGroup | None = None,
) -> Iterator[LibimgStream]:
    """A LIBIMG picture written as it comes (:meth:`LibimgStream.write`,
    bands of rows from the top); the three files appear together when the
    block ends, or none does (with ``group``: with its files). The
    run-length header, which holds each plane's CRC-32, is written last,
    over room kept for it.

    Examples
    --------
    >>> import tempfile
    >>> stem = Path(tempfile.mkdtemp()) / "flat"
    >>> with libimg_stream(stem, 3, 2, run_length=True) as stream:
    ...     stream.write(np.zeros((1, 3, 3), np.uint8))
    ...     stream.write(np.ones((1, 3, 3), np.uint8))
    >>> read_libimg(stem)[..., 0].tolist()
    [[0, 0, 0], [1, 1, 1]]
    """
    if not (1 <= width <= LARGEST_SIDE and 1 <= height <= LARGEST_SIDE):
        raise ImageFileError(
            f"a plane is 1 to {LARGEST_SIDE} pixels on each side, not {width}x{height}"
        )
    _check_form(width, height, run_length)
    paths = checked_channel_paths(stem)
    with atomic_group(group) as files, ExitStack() as open_files:
        yield from _streamed(paths, files, open_files, width, height, run_length)


@contextmanager
def plane_stream(
    path: Path, width: int, height: int, run_length: bool = False, group: AtomicGroup | None = None
) -> Iterator[LibimgStream]:
    """One plane file (an indexed picture's ``.idx``, say) written as it
    comes, as :func:`libimg_stream` writes three; ``path`` is the file's own
    name, already checked.

    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "plane.idx"
    >>> with plane_stream(path, 2, 2) as stream:
    ...     stream.write(np.array([[1, 2]], np.uint8))
    ...     stream.write(np.array([[3, 4]], np.uint8))
    >>> read_plane(path)[0].tolist()
    [[1, 2], [3, 4]]
    """
    if not (1 <= width <= LARGEST_SIDE and 1 <= height <= LARGEST_SIDE):
        raise ImageFileError(
            f"a plane is 1 to {LARGEST_SIDE} pixels on each side, not {width}x{height}"
        )
    _check_form(width, height, run_length)
    with atomic_group(group) as files, ExitStack() as open_files:
        yield from _streamed((path,), files, open_files, width, height, run_length)


def _streamed(
    paths: tuple[Path, ...],
    files: AtomicGroup,
    open_files: ExitStack,
    width: int,
    height: int,
    run_length: bool,
) -> Iterator[LibimgStream]:
    sinks = [open_files.enter_context(files.stream(path)) for path in paths]
    stream = LibimgStream(paths, sinks, width, height, run_length)
    if run_length:
        for sink in sinks:
            sink.write(bytes(HEADER.size))
    yield stream
    stream.finish()


def checked_channel_paths(stem: str | Path) -> tuple[Path, Path, Path]:
    """The channel files of a picture to write, once the picture's own name
    passes :func:`portray.atomic.check_picture_name` (``.exr`` names no
    picture, nor does ``/dev/full``)."""
    check_picture_name(libimg_stem(check_name(stem)))
    return channel_paths(stem)


def _checked_plane(plane: np.ndarray) -> np.ndarray:
    plane = np.asarray(plane)
    if plane.dtype != np.uint8 or plane.ndim != 2:
        raise ImageFileError(
            f"a plane is (height, width) uint8, not {plane.dtype} of shape {plane.shape}"
        )
    height, width = plane.shape
    if not (1 <= width <= LARGEST_SIDE and 1 <= height <= LARGEST_SIDE):
        raise ImageFileError(
            f"a plane is 1 to {LARGEST_SIDE} pixels on each side, not {width}x{height}"
        )
    return np.ascontiguousarray(plane)
