"""Reading and writing images through OpenImageIO; writes are atomic
(:mod:`portray.atomic`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from portray.atomic import atomic_path
from portray.errors import PortrayError

# OpenEXR's convention for CIE XYZ data in R, G, B: these "primaries" and
# equal-energy white (OpenEXR, "Technical Introduction", chromaticities).
XYZ_CHROMATICITIES = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1 / 3, 1 / 3)


def _oiio() -> Any:
    try:
        import OpenImageIO
    except ImportError as error:  # pragma: no cover - a dependency
        raise PortrayError(
            f"writing images needs OpenImageIO (pip install OpenImageIO): {error}"
        ) from None
    return OpenImageIO


def write_image(path: Path, pixels: np.ndarray, attributes: dict[str, Any] | None = None) -> None:
    """Writes ``(height, width, channels)`` pixels; the extension picks the format."""
    oiio = _oiio()
    height, width, channels = pixels.shape
    type_name = {
        np.dtype("float32"): "float",
        np.dtype("uint8"): "uint8",
        np.dtype("uint16"): "uint16",
    }
    spec = oiio.ImageSpec(width, height, channels, type_name[pixels.dtype])
    # zlib's level 4 rather than OpenImageIO's 6: a 512 x 512 render's PNG
    # is written in 13 ms rather than 22-24 ms, and is up to a fifth larger.
    spec.attribute("png:compressionLevel", 4)
    for name, value in (attributes or {}).items():
        if isinstance(value, tuple):
            spec.attribute(name, oiio.TypeDesc(f"float[{len(value)}]"), value)
        else:
            spec.attribute(name, value)
    with atomic_path(path) as temporary:
        output = oiio.ImageOutput.create(str(temporary))
        if output is None:
            raise PortrayError(f"{path}: cannot write this format: {oiio.geterror()}")
        ok = output.open(str(temporary), spec) and output.write_image(np.ascontiguousarray(pixels))
        error = output.geterror()
        output.close()
        if not ok:
            raise PortrayError(f"{path}: cannot write: {error}")


def read_image(path: Path) -> tuple[np.ndarray, dict[str, Any]]:
    """Pixels as float32 ``(height, width, channels)`` and the metadata."""
    pixels, attributes, _ = read_image_and_format(path)
    return pixels, attributes


def read_image_and_format(path: Path) -> tuple[np.ndarray, dict[str, Any], str]:
    """As :func:`read_image`, and the file's pixel type (``"uint8"``,
    ``"uint16"``, ``"half"``, ``"float"``...); integer types are scaled to
    [0, 1]."""
    oiio = _oiio()
    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise PortrayError(f"{path}: cannot read the image: {oiio.geterror()}")
    try:
        spec = image.spec()
        pixels = image.read_image("float")
        error = image.geterror()
        attributes = {attribute.name: attribute.value for attribute in spec.extra_attribs}
        pixel_type = str(spec.format)
    finally:
        image.close()
    if pixels is None:
        raise PortrayError(f"{path}: cannot read the image: {error or 'unreadable pixels'}")
    shaped = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    return shaped, attributes, pixel_type


def write_xyz_exr(path: Path, xyz: np.ndarray, attributes: dict[str, Any]) -> None:
    """Float XYZ in the R, G, B channels, marked by the chromaticities attribute."""
    write_image(
        path,
        np.asarray(xyz, dtype=np.float32),
        {"chromaticities": XYZ_CHROMATICITIES, **attributes},
    )
