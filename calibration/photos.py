"""The photographs of a session: found in a folder in name order, read
through OpenImageIO and made linear (16-bit and float files are taken as
linear camera data, 8-bit ones as sRGB-encoded camera renderings such as
JPEGs), and, for the simulator, written the same way."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from calibration.geometry import MeasurementError

SUFFIXES = (".tif", ".tiff", ".exr", ".png", ".jpg", ".jpeg")
ENCODINGS = ("auto", "linear", "srgb")


def _natural_key(path: Path) -> list[object]:
    # IMG_9.jpg before IMG_10.jpg, as a person numbers photographs.
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", path.name)]


def list_photos(folder: Path) -> list[Path]:
    """The image files in ``folder``, in natural name order."""
    if not folder.is_dir():
        raise MeasurementError(f"{folder}: not a folder of photographs")
    found = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES]
    return sorted(found, key=_natural_key)


def srgb_decode(values: np.ndarray) -> np.ndarray:
    result: np.ndarray = np.where(
        values <= 0.04045, values / 12.92, ((values + 0.055) / 1.055) ** 2.4
    )
    return result


def srgb_encode(values: np.ndarray) -> np.ndarray:
    values = np.clip(values, 0.0, 1.0)
    result: np.ndarray = np.where(
        values <= 0.0031308, 12.92 * values, 1.055 * values ** (1 / 2.4) - 0.055
    )
    return result


def read_photo(path: Path, encoding: str = "auto") -> tuple[np.ndarray, str]:
    """``(h, w, 3)`` float32 linear camera RGB of a photograph, and the
    encoding it was decoded from (``linear`` or ``srgb``)."""
    from portray.errors import PortrayError
    from portray.imageio import read_image_and_format

    try:
        pixels, _, pixel_type = read_image_and_format(path)
    except PortrayError as error:
        raise MeasurementError(str(error)) from None
    if pixels.shape[2] < 3:
        raise MeasurementError(f"{path.name}: a colour photograph is needed, not grey")
    rgb = pixels[..., :3]
    if not np.isfinite(rgb).all():
        raise MeasurementError(f"{path.name}: the photograph holds NaN or infinite values")
    if encoding == "auto":
        encoding = "srgb" if pixel_type in ("uint8", "int8") else "linear"
    if encoding == "srgb":
        rgb = srgb_decode(rgb)
    elif encoding != "linear":
        raise ValueError(f"encoding {encoding!r}: expected one of {', '.join(ENCODINGS)}")
    return np.ascontiguousarray(rgb, dtype=np.float32), encoding


def code_step(level: np.ndarray, encoding: str) -> np.ndarray:
    """The linear size of one code step of an 8-bit sRGB file at linear
    ``level`` (zero for linear files, whose steps are negligible)."""
    level = np.asarray(level, dtype=float)
    if encoding != "srgb":
        return np.zeros_like(level)
    value = srgb_encode(level)
    slope = np.where(value <= 0.04045, 1 / 12.92, 2.4 / 1.055 * ((value + 0.055) / 1.055) ** 1.4)
    result: np.ndarray = slope / 255
    return result


def write_photo(path: Path, linear: np.ndarray) -> None:
    """Writes linear ``[0, 1]`` camera RGB as a camera would: 16-bit linear
    TIFF for ``.tif``/``.tiff``, 8-bit sRGB-encoded for ``.jpg``/``.png``."""
    from portray.imageio import write_image

    linear = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    suffix = path.suffix.lower()
    if suffix in (".tif", ".tiff"):
        write_image(path, np.round(linear * 65535).astype(np.uint16))
    elif suffix in (".jpg", ".jpeg", ".png"):
        write_image(path, np.round(srgb_encode(linear) * 255).astype(np.uint8))
    else:
        raise ValueError(f"{path}: photographs are written as .tif, .jpg or .png")
