"""Reading and writing images through OpenImageIO; every write goes through
:mod:`portray.atomic` and is checked (every byte written, or read back)."""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from portray.atomic import AtomicGroup, WriteError, atomic_group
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
    oiio = _oiio()
    pixels = np.ascontiguousarray(pixels)
    spec = _spec(oiio, pixels, attributes)
    with atomic_group(group) as files:
        if path.suffix.lower() in STREAMED_SUFFIXES and _STREAMS:
            files.write_bytes(path, _encoded(oiio, path, pixels, spec))
            return
        with files.path(path) as temporary:
            _library_write(oiio, path, str(temporary), pixels, spec, files)
            _check_read_back(oiio, path, temporary, pixels, files)


def check_image_name(path: Path) -> None:
    """Refuses a name whose extension OpenImageIO has no writer for."""
    oiio = _oiio()
    if oiio.ImageOutput.create(str(path)) is None:
        raise PortrayError(f"{path}: cannot write this format: {_one_line(oiio.geterror())}")


def _spec(oiio: Any, pixels: np.ndarray, attributes: dict[str, Any] | None) -> Any:
    height, width, channels = pixels.shape
    spec = oiio.ImageSpec(width, height, channels, _TYPE_NAMES[pixels.dtype])
    # zlib's level 4 rather than OpenImageIO's 6: a 512 x 512 render's PNG
    # is written in 13 ms rather than 22-24 ms, and is up to a fifth larger.
    spec.attribute("png:compressionLevel", 4)
    for name, value in (attributes or {}).items():
        if isinstance(value, tuple):
            spec.attribute(name, oiio.TypeDesc(f"float[{len(value)}]"), value)
        else:
            spec.attribute(name, value)
    return spec


def _encoded(oiio: Any, path: Path, pixels: np.ndarray, spec: Any) -> bytes:
    """The file's bytes, encoded into a pipe that a thread drains (the
    library releases the interpreter lock while it writes)."""
    read_end, write_end = os.pipe()
    chunks: list[bytes] = []
    reader = threading.Thread(target=_drain, args=(read_end, chunks), daemon=True)
    reader.start()
    try:
        _library_write(oiio, path, f"/dev/fd/{write_end}", pixels, spec, None)
    finally:
        os.close(write_end)
        reader.join()
        os.close(read_end)
    return b"".join(chunks)


def _drain(descriptor: int, chunks: list[bytes]) -> None:
    while chunk := os.read(descriptor, 1 << 20):
        chunks.append(chunk)


def _library_write(
    oiio: Any, path: Path, name: str, pixels: np.ndarray, spec: Any, files: AtomicGroup | None
) -> None:
    """OpenImageIO writes ``name`` in the format that ``path``'s extension
    names; what the image libraries print themselves is kept for the error."""
    output = oiio.ImageOutput.create(str(path))
    if output is None:
        raise PortrayError(f"{path}: cannot write this format: {_one_line(oiio.geterror())}")
    with _captured_stderr() as noise:
        try:
            ok = output.open(name, spec) and output.write_image(pixels)
            error = output.geterror()
        finally:
            # close() reports success or failure; geterror() after it may
            # hold warnings (TIFF's Exif directory) from a good write.
            closed = output.close()
    if not (ok and closed):
        problem = _one_line(error or "".join(noise)) or "the image library reported a failure"
        if files is None:
            raise WriteError(f"{path}: cannot write: {problem}")
        raise files.failure(path, problem)
    if "".join(noise):
        # A good write's warnings are the user's to see, as before.
        sys.stderr.write("".join(noise))


def _check_read_back(
    oiio: Any, path: Path, temporary: Path, pixels: np.ndarray, files: AtomicGroup
) -> None:
    """Reads the written file back whole: libraries have reported success
    for files that a full disk or a file-size limit cut short. Lossless
    formats at the written pixel type must give back the very pixels."""
    image = oiio.ImageInput.open(str(temporary))
    if image is None:
        raise files.failure(path, f"it does not read back: {_one_line(oiio.geterror())}")
    try:
        spec = image.spec()
        back = image.read_image(_TYPE_NAMES[pixels.dtype])
        error = image.geterror()
    finally:
        image.close()
    if back is None:
        raise files.failure(path, f"it does not read back: {_one_line(error)}")
    back = np.asarray(back).reshape(spec.height, spec.width, spec.nchannels)
    exact = path.suffix.lower() in LOSSLESS_SUFFIXES and str(spec.format) == str(
        _TYPE_NAMES[pixels.dtype]
    )
    if back.shape != pixels.shape or (
        exact and not np.array_equal(back, pixels, equal_nan=pixels.dtype.kind == "f")
    ):
        raise files.failure(path, "what reads back differs from what was written")


@contextmanager
def _captured_stderr() -> Iterator[list[str]]:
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
    with _captured_stderr() as noise:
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
