"""Reading and writing images through OpenImageIO; every write goes through
:mod:`portray.atomic` and is checked (every byte written, or read back)."""

from __future__ import annotations

import hashlib
import os
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from portray.atomic import AtomicGroup, StagedFile, WriteError, atomic_group
from portray.errors import PortrayError

# OpenEXR's convention for CIE XYZ data in R, G, B: these "primaries" and
# equal-energy white (OpenEXR, "Technical Introduction", chromaticities).
XYZ_CHROMATICITIES = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1 / 3, 1 / 3)

# Formats the libraries write front to back: encoded into a pipe and then
# written by portray.atomic, which checks every byte. So libjpeg, which
# ends the whole process when a write fails, never meets a full disk.
STREAMED_SUFFIXES = (".png", ".jpg", ".jpeg")
_STREAMS = os.path.isdir("/dev/fd")
# Formats whose pixels read back exactly as written, at the stored type.
LOSSLESS_SUFFIXES = (".exr", ".png", ".tif", ".tiff")
_TYPE_NAMES = {
    np.dtype("float32"): "float",
    np.dtype("uint8"): "uint8",
    np.dtype("uint16"): "uint16",
}


class ImageReadError(PortrayError):
    """A picture the decoder could not read whole; ``problem`` is the
    decoder's own word for it."""

    def __init__(self, path: Path, problem: str) -> None:
        super().__init__(f"{path}: cannot read the image: {problem}")
        self.path = path
        self.problem = problem


def _oiio() -> Any:
    try:
        import OpenImageIO
    except ImportError as error:  # pragma: no cover - a dependency
        raise PortrayError(
            f"writing images needs OpenImageIO (pip install OpenImageIO): {error}"
        ) from None
    return OpenImageIO


def write_image(
    path: Path,
    pixels: np.ndarray,
    attributes: dict[str, Any] | None = None,
    group: AtomicGroup | None = None,
) -> None:
    """Writes ``(height, width, channels)`` pixels; the extension picks the
    format. Alone, or as one file of ``group`` (:mod:`portray.atomic`)."""
    pixels = np.ascontiguousarray(pixels)
    height, width, channels = pixels.shape
    with image_stream(path, width, height, channels, pixels.dtype, attributes, group) as stream:
        stream.write(pixels)


class ImageStream:
    """An image being written from the top, a band of whole rows at a time
    (made by :func:`image_stream`)."""

    def __init__(self, output: _Output, width: int, height: int, channels: int) -> None:
        self._output = output
        self.width, self.height, self.channels = width, height, channels
        self.rows_written = 0
        # What a lossless read-back must give again, without the pixels.
        self.digest = _pixel_digest()

    def write(self, rows: np.ndarray) -> None:
        """Writes the next ``(rows, width, channels)`` pixels."""
        rows = np.ascontiguousarray(rows)
        if rows.ndim != 3 or rows.shape[1:] != (self.width, self.channels):
            raise ValueError(
                f"a band of rows of {self.width} pixels of {self.channels} channels, "
                f"not of shape {rows.shape}"
            )
        first, last = self.rows_written, self.rows_written + rows.shape[0]
        if last > self.height:
            raise ValueError(f"rows {first} to {last} of an image {self.height} rows high")
        self._output.call(lambda output: output.write_scanlines(first, last, 0, rows))
        self.digest.update(rows.data)
        self.rows_written = last


@contextmanager
def image_stream(
    path: Path,
    width: int,
    height: int,
    channels: int,
    dtype: np.dtype[Any] | type[np.generic],
    attributes: dict[str, Any] | None = None,
    group: AtomicGroup | None = None,
) -> Iterator[ImageStream]:
    """An image written as it comes (:meth:`ImageStream.write`, bands of
    rows from the top), with what :func:`write_image` promises: through
    :mod:`portray.atomic` (alone, or as one file of ``group``), checked
    once whole (every byte of a piped format written; other formats read
    back, in bands, and for lossless ones compared by digest with what
    was written). A block that raises, or leaves rows unwritten, writes
    nothing.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> with image_stream(folder / "ramp.png", 4, 3, 3, np.uint8) as stream:
    ...     stream.write(np.zeros((2, 4, 3), np.uint8))
    ...     stream.write(np.full((1, 4, 3), 255, np.uint8))
    >>> read_image(folder / "ramp.png")[0][:, 0, 0].tolist()
    [0.0, 0.0, 1.0]
    """
    oiio = _oiio()
    spec = _spec(oiio, width, height, channels, np.dtype(dtype), attributes)
    with atomic_group(group) as files:
        if path.suffix.lower() in STREAMED_SUFFIXES and _STREAMS:
            with files.stream(path) as sink, _piped(sink) as name:
                output = _Output(oiio, path, name, spec, None)
                stream = ImageStream(output, width, height, channels)
                with output:
                    yield stream
                    _check_complete(stream)
            return
        with files.path(path) as temporary:
            output = _Output(oiio, path, str(temporary), spec, files)
            stream = ImageStream(output, width, height, channels)
            with output:
                yield stream
                _check_complete(stream)
            _check_read_back(oiio, path, temporary, stream, np.dtype(dtype), files)


def _check_complete(stream: ImageStream) -> None:
    if stream.rows_written != stream.height:
        raise ValueError(f"{stream.rows_written} of the image's {stream.height} rows written")


def check_image_name(path: Path) -> None:
    """Refuses a name whose extension OpenImageIO has no writer for."""
    oiio = _oiio()
    if oiio.ImageOutput.create(str(path)) is None:
        raise PortrayError(f"{path}: cannot write this format: {_one_line(oiio.geterror())}")


def _spec(
    oiio: Any,
    width: int,
    height: int,
    channels: int,
    dtype: np.dtype[Any],
    attributes: dict[str, Any] | None,
) -> Any:
    spec = oiio.ImageSpec(width, height, channels, _TYPE_NAMES[dtype])
    # zlib's level 4 rather than OpenImageIO's 6: a 512 x 512 render's PNG
    # is written in 13 ms rather than 22-24 ms, and is up to a fifth larger.
    spec.attribute("png:compressionLevel", 4)
    for name, value in (attributes or {}).items():
        if isinstance(value, tuple):
            spec.attribute(name, oiio.TypeDesc(f"float[{len(value)}]"), value)
        else:
            spec.attribute(name, value)
    return spec


@contextmanager
def _piped(sink: StagedFile) -> Iterator[str]:
    """A name for the library to write the file into: a pipe, which a
    thread drains into ``sink`` (the library releases the interpreter lock
    while it writes). A write to ``sink`` that fails is raised once the
    library is done; the thread drains the rest meanwhile, so that the
    library never meets the failure."""
    read_end, write_end = os.pipe()
    failures: list[WriteError] = []
    reader = threading.Thread(target=_drain, args=(read_end, sink, failures), daemon=True)
    reader.start()
    try:
        yield f"/dev/fd/{write_end}"
    finally:
        os.close(write_end)
        reader.join()
        os.close(read_end)
    if failures:
        raise failures[0]


def _drain(descriptor: int, sink: StagedFile, failures: list[WriteError]) -> None:
    while chunk := os.read(descriptor, 1 << 20):
        if not failures:
            try:
                sink.write(chunk)
            except WriteError as error:
                failures.append(error)


class _Output:
    """One OpenImageIO output, opened on ``name`` in the format that
    ``path``'s extension names, as a context manager that closes it; what
    the image libraries print themselves is kept for the error, or shown
    after a good write (TIFF's Exif directory warnings, as before)."""

    def __init__(
        self, oiio: Any, path: Path, name: str, spec: Any, files: AtomicGroup | None
    ) -> None:
        self._path = path
        self._files = files
        self._noise: list[str] = []
        self._output = oiio.ImageOutput.create(str(path))
        if self._output is None:
            raise PortrayError(f"{path}: cannot write this format: {_one_line(oiio.geterror())}")
        self._open = False
        self.call(lambda output: output.open(name, spec))
        self._open = True

    def call(self, step: Callable[[Any], bool]) -> None:
        """Runs one step of the library's writing; a failure closes the
        output and raises its error."""
        with captured_stderr() as noise:
            ok = step(self._output)
            error = "" if ok else self._output.geterror()
        self._noise += noise
        if not ok:
            self._close()
            self._fail(error)

    def __enter__(self) -> _Output:
        return self

    def __exit__(self, kind: object, *_: object) -> None:
        if not self._open:
            return
        closed = self._close()
        if kind is not None:
            return
        if not closed:
            self._fail("")
        if "".join(self._noise):
            sys.stderr.write("".join(self._noise))

    def _close(self) -> bool:
        # close() reports success or failure; geterror() after it may hold
        # warnings (TIFF's Exif directory) from a good write.
        self._open = False
        with captured_stderr() as noise:
            closed: bool = self._output.close()
        self._noise += noise
        return closed

    def _fail(self, error: str) -> None:
        noise = "".join(self._noise)
        problem = _one_line(error or noise) or "the image library reported a failure"
        if self._files is None:
            raise WriteError(f"{self._path}: cannot write: {problem}")
        raise self._files.failure(self._path, problem)


# Rows read back at a time: a few OpenEXR blocks of a big picture (1.5 MiB
# of float32 at 8192 wide), not the picture: a mebibyte of pixels took 35 MiB.
_READ_BACK_PIXELS = 1 << 17


def _check_read_back(
    oiio: Any,
    path: Path,
    temporary: Path,
    stream: ImageStream,
    dtype: np.dtype[Any],
    files: AtomicGroup,
) -> None:
    """Reads the written file back whole, in bands: libraries have reported
    success for files that a full disk or a file-size limit cut short.
    Lossless formats at the written pixel type must give back the very
    pixels (the digest of what was written)."""
    image = oiio.ImageInput.open(str(temporary))
    if image is None:
        raise files.failure(path, f"it does not read back: {_one_line(oiio.geterror())}")
    digest = _pixel_digest()
    try:
        spec = image.spec()
        width, channels = stream.width, stream.channels
        if (spec.width, spec.height, spec.nchannels) != (width, stream.height, channels):
            raise files.failure(path, "what reads back differs from what was written")
        rows = max(1, _READ_BACK_PIXELS // max(width, 1))
        for first in range(0, spec.height, rows):
            last = min(first + rows, spec.height)
            back = image.read_scanlines(0, 0, first, last, 0, 0, channels, _TYPE_NAMES[dtype])
            if back is None:
                raise files.failure(path, f"it does not read back: {_one_line(image.geterror())}")
            digest.update(np.ascontiguousarray(back, dtype=dtype).data)
    finally:
        image.close()
    exact = path.suffix.lower() in LOSSLESS_SUFFIXES and str(spec.format) == str(_TYPE_NAMES[dtype])
    if exact and digest.digest() != stream.digest.digest():
        raise files.failure(path, "what reads back differs from what was written")


def _pixel_digest() -> Any:
    """A digest of pixels written, to compare with those read back: SHA-1
    (not for security: for sameness), which OpenSSL runs on the SHA
    instructions where the processor has them. A 4096 x 4096 float picture
    is 192 MiB, hashed twice: 0.25 s of BLAKE2b's 0.46 s (Xeon, 2026-12)."""
    return hashlib.sha1(usedforsecurity=False)


@contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Standard error, at the descriptor, into a pipe for the block: libjpeg
    and others print there themselves. The text is in the list after the
    block. A non-blocking pipe, so that a
    library printing more than the pipe holds loses text rather than hangs."""
    captured: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield captured
        return
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    os.set_blocking(read_end, False)
    os.dup2(write_end, 2)
    os.close(write_end)
    try:
        yield captured
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        captured.append(_read_all(read_end).decode("utf-8", "replace"))
        os.close(read_end)


def _read_all(descriptor: int) -> bytes:
    chunks = []
    try:
        while chunk := os.read(descriptor, 65536):
            chunks.append(chunk)
    except BlockingIOError:
        pass
    return b"".join(chunks)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def read_image(path: Path) -> tuple[np.ndarray, dict[str, Any]]:
    """Pixels as float32 ``(height, width, channels)`` and the metadata."""
    pixels, attributes, _ = read_image_and_format(path)
    return pixels, attributes


def read_image_and_format(path: Path) -> tuple[np.ndarray, dict[str, Any], str]:
    """As :func:`read_image`, and the file's pixel type (``"uint8"``,
    ``"uint16"``, ``"half"``, ``"float"``...); integer types are scaled to
    [0, 1].

    Strict: any error or warning of the decoder refuses the file (a JPEG
    cut short decodes, grey where the data ran out, with only a warning),
    in one message; what the image libraries print themselves is kept out
    of the user's terminal."""
    oiio = _oiio()
    with captured_stderr() as noise:
        image = oiio.ImageInput.open(str(path))
        if image is None:
            problem = oiio.geterror()
        else:
            try:
                spec = image.spec()
                pixels = image.read_image("float")
                problem = image.geterror() or oiio.geterror()
                attributes = {attribute.name: attribute.value for attribute in spec.extra_attribs}
                pixel_type = str(spec.format)
            finally:
                image.close()
    problem = problem or _decoder_complaint("".join(noise))
    if image is None or problem or pixels is None:
        # The first line says it; OpenImageIO's further lines repeat it.
        said = next((line.strip() for line in problem.splitlines() if line.strip()), "")
        raise ImageReadError(path, said or "unreadable pixels")
    shaped = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    return shaped, attributes, pixel_type


def read_header(path: Path) -> tuple[int, int, int, str, dict[str, Any]]:
    """A picture file's width, height, channels, pixel type and metadata,
    without its pixels (refused as :func:`read_image_and_format` refuses)."""
    with read_scanlines(path) as reader:
        return reader.width, reader.height, reader.channels, reader.pixel_type, reader.attributes


class ScanlineReader:
    """An open picture file whose rows are read a band at a time
    (:func:`read_scanlines`); integer types are scaled to [0, 1]."""

    def __init__(self, path: Path, image: Any) -> None:
        self._path, self._image = path, image
        spec = image.spec()
        self.width, self.height, self.channels = spec.width, spec.height, spec.nchannels
        self.pixel_type = str(spec.format)
        self.attributes = {attribute.name: attribute.value for attribute in spec.extra_attribs}

    def __call__(self, top: int, bottom: int) -> np.ndarray:
        """Rows ``top`` to ``bottom`` (not included), float32."""
        oiio = _oiio()
        with captured_stderr() as noise:
            pixels = self._image.read_scanlines(0, 0, top, bottom, 0, 0, self.channels, "float")
            problem = self._image.geterror() or oiio.geterror()
        problem = problem or _decoder_complaint("".join(noise))
        if problem or pixels is None:
            said = next((line.strip() for line in problem.splitlines() if line.strip()), "")
            raise ImageReadError(self._path, said or "unreadable pixels")
        result: np.ndarray = np.asarray(pixels, dtype=np.float32).reshape(
            bottom - top, self.width, self.channels
        )
        return result


@contextmanager
def read_scanlines(path: Path) -> Iterator[ScanlineReader]:
    """The picture at ``path`` open for reading in bands of rows, as
    strictly as :func:`read_image_and_format` reads it whole: any error or
    warning of the decoder, in whichever band, refuses the file."""
    oiio = _oiio()
    with captured_stderr() as noise:
        image = oiio.ImageInput.open(str(path))
        problem = oiio.geterror() if image is None else ""
    problem = problem or _decoder_complaint("".join(noise))
    if image is None or problem:
        if image is not None:
            image.close()
        said = next((line.strip() for line in problem.splitlines() if line.strip()), "")
        raise ImageReadError(path, said or "unreadable pixels")
    try:
        yield ScanlineReader(path, image)
    finally:
        with captured_stderr():
            image.close()


# What libpng says of many good files' colour profiles, about the profile
# alone: the pixels are whole.
_HARMLESS = ("iCCP: known incorrect sRGB profile", "iCCP: profile 'ICC Profile'")


def _decoder_complaint(printed: str) -> str:
    lines = [line for line in printed.splitlines() if line.strip()]
    return "; ".join(line for line in lines if not any(h in line for h in _HARMLESS))


def write_xyz_exr(
    path: Path, xyz: np.ndarray, attributes: dict[str, Any], group: AtomicGroup | None = None
) -> None:
    """Float XYZ in the R, G, B channels, marked by the chromaticities attribute."""
    write_image(
        path,
        np.asarray(xyz, dtype=np.float32),
        {"chromaticities": XYZ_CHROMATICITIES, **attributes},
        group,
    )
