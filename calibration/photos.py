"""The photographs of a session: found in a folder in name order, read
through OpenImageIO, or LibRaw for camera RAW files (:mod:`calibration.raw`),
and made linear (RAW, 16-bit and float files are taken as linear camera
data, 8-bit ones as sRGB-encoded camera renderings such as JPEGs), and, for
the simulator, written the same way. What a file is comes from its first
bytes (:func:`photo_kind`), its name only where they say nothing."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from calibration import raw
from calibration.geometry import MeasurementError
from calibration.photo_errors import damaged_photo
from calibration.tone import SRGB, ToneCurve, srgb_encode

SUFFIXES = (".tif", ".tiff", ".exr", ".png", ".jpg", ".jpeg", *raw.RAW_SUFFIXES)
ENCODINGS = ("auto", "linear", "srgb")

# What each suffix says a file is, where its first bytes do not.
_SUFFIX_KINDS = {
    ".tif": "tiff",
    ".tiff": "tiff",
    ".exr": "exr",
    ".png": "png",
    ".jpg": "jpeg",
    ".jpeg": "jpeg",
    **dict.fromkeys(raw.RAW_SUFFIXES, "raw"),
}
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_EXR_MAGIC = b"\x76\x2f\x31\x01"


def _natural_key(path: Path) -> list[object]:
    # IMG_9.jpg before IMG_10.jpg, as a person numbers photographs.
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", path.name)]


def list_photos(folder: Path) -> list[Path]:
    """The image files in ``folder``, in natural name order."""
    if not folder.is_dir():
        raise MeasurementError(f"{folder}: not a folder of photographs")
    found = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES]
    return sorted(found, key=_natural_key)


def photo_kind(data: bytes, suffix: str) -> str:
    """What a photograph file is: ``jpeg``, ``png``, ``tiff``, ``exr`` or
    ``raw`` by its first bytes ``data``; by its ``suffix`` where they say
    nothing (a file cut short to a few bytes, a TIFF too damaged to tell a
    RAW from), and ``""`` where neither does.

    Examples
    --------
    >>> photo_kind(b"\\xff\\xd8\\xff\\xe0", ".tif"), photo_kind(b"", ".NEF")
    ('jpeg', 'raw')
    """
    if data.startswith(b"\xff\xd8"):
        return "jpeg"
    if data.startswith(_PNG_SIGNATURE):
        return "png"
    if data.startswith(_EXR_MAGIC):
        return "exr"
    found = raw.raw_format(data)
    by_name = _SUFFIX_KINDS.get(suffix.lower(), "")
    if found:
        return "raw"
    if found is None:  # a TIFF too damaged to tell a RAW from: its name decides
        return "raw" if by_name == "raw" else "tiff"
    if raw.is_tiff(data):
        return "tiff"
    return by_name


def read_photo(
    path: Path, encoding: str = "auto", tone: ToneCurve = SRGB
) -> tuple[np.ndarray, str]:
    """``(h, w, 3)`` float32 linear camera RGB of a photograph, and the
    encoding it was decoded from (``linear`` or ``srgb``; a RAW is linear
    whatever the encoding asked). 8-bit codes are made linear by the
    camera's ``tone`` curve (:mod:`calibration.tone`; sRGB unless
    estimated). A file the decoder complains of in any way is refused
    (:func:`read_strictly`)."""
    if encoding not in ENCODINGS:
        raise ValueError(f"encoding {encoding!r}: expected one of {', '.join(ENCODINGS)}")
    pixels, pixel_type = read_strictly(path)
    if pixel_type == "raw":
        if encoding == "srgb":
            raise MeasurementError(
                f"{path.name}: a RAW photograph is linear camera data, not sRGB-encoded; "
                "leave --photo-encoding at auto (or say linear)"
            )
        encoding = "linear"
    if pixels.shape[2] < 3:
        raise MeasurementError(f"{path.name}: a colour photograph is needed, not grey")
    rgb = pixels[..., :3]
    if not np.isfinite(rgb).all():
        raise MeasurementError(f"{path.name}: the photograph holds NaN or infinite values")
    if encoding == "auto":
        encoding = "srgb" if pixel_type in ("uint8", "int8") else "linear"
    if encoding == "srgb":
        rgb = tone.linear(rgb)
    return np.ascontiguousarray(rgb, dtype=np.float32), encoding


def read_strictly(path: Path) -> tuple[np.ndarray, str]:
    """Pixels ``(h, w, channels)`` float32 (integer types scaled to [0, 1])
    and the file's pixel type (``raw`` for a camera RAW, read by
    :func:`calibration.raw.read_raw`), through the strict reader every
    command uses (:func:`portray.imageio.read_image_and_format`, which
    refuses any error or warning of the decoder). A JPEG's markers are also
    walked, because libjpeg stops reading at the last scan and leaves damage
    after it unreported; a PNG's chunks are checked likewise (libpng would
    print its complaint to the terminal besides). Each by what the file
    holds (:func:`photo_kind`), whatever its name says."""
    from portray.imageio import ImageReadError, read_image_and_format

    if not path.is_file():
        raise MeasurementError(f"{path}: no such photograph")
    data = path.read_bytes()
    kind = photo_kind(data, path.suffix)
    if kind == "raw":
        return raw.read_raw(path, data), "raw"
    checks = {"jpeg": jpeg_structure_problem, "png": png_structure_problem}
    check = checks.get(kind)
    if check is not None:
        problem = check(data)
        if problem:
            raise damaged_photo(path, problem)
    try:
        pixels, _, pixel_type = read_image_and_format(path)
    except ImageReadError as error:
        raise damaged_photo(path, error.problem) from None
    if kind == "jpeg":
        # Whole (checked above), so decoded again from its coefficients,
        # without the decoder's rounding: patch means finer than a code.
        from calibration.jpeg import decode_jpeg

        precise = decode_jpeg(path)
        if precise is not None and precise.shape[:2] == pixels.shape[:2]:
            pixels = precise
    return pixels, pixel_type


# Markers with no length field: start and end of image, the restart
# markers, and TEM.
_STANDALONE = {0xD8, 0xD9, 0x01, *range(0xD0, 0xD8)}


def jpeg_structure_problem(data: bytes) -> str:
    """What is wrong with a JPEG's marker structure, or ``""``: it must
    start with SOI, every segment must fit in the file, every scan's
    entropy-coded data must end at a marker, and the image must end with
    EOI (bytes after EOI, such as a phone's appended data, are allowed)."""
    if data[:2] != b"\xff\xd8":
        return "not a JPEG: no start-of-image marker"
    position = 2
    while True:
        if position + 2 > len(data):
            return "premature end of the JPEG file: no end-of-image marker"
        if data[position] != 0xFF:
            return f"corrupt JPEG data: no marker at byte {position}"
        marker = data[position + 1]
        if marker == 0xFF:  # fill bytes before a marker
            position += 1
            continue
        if marker == 0xD9:
            return ""
        if marker in _STANDALONE or marker == 0x00:
            return f"corrupt JPEG data: marker 0x{marker:02x} out of place at byte {position}"
        if position + 4 > len(data):
            return "premature end of the JPEG file inside a segment header"
        length = int.from_bytes(data[position + 2 : position + 4], "big")
        end = position + 2 + length
        if length < 2 or end > len(data):
            return "premature end of the JPEG file inside a segment"
        position = end
        if marker == 0xDA:  # start of scan: entropy-coded data follows
            position = _after_entropy_data(data, position)
            if position < 0:
                return "premature end of the JPEG file inside the image data"


def png_structure_problem(data: bytes) -> str:
    """What is wrong with a PNG's chunk structure, or ``""``: the
    signature, every chunk whole with its CRC right, and IEND last."""
    import zlib

    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return "not a PNG: no PNG signature"
    position = 8
    while position + 12 <= len(data):
        length = int.from_bytes(data[position : position + 4], "big")
        end = position + 12 + length
        if end > len(data):
            return "premature end of the PNG file inside a chunk"
        kind = data[position + 4 : position + 8]
        crc = int.from_bytes(data[end - 4 : end], "big")
        if zlib.crc32(data[position + 4 : end - 4]) != crc:
            return f"corrupt PNG data: CRC error in chunk at byte {position}"
        if kind == b"IEND":
            return ""
        position = end
    return "premature end of the PNG file: no IEND chunk"


def _after_entropy_data(data: bytes, position: int) -> int:
    """The offset of the marker that ends the entropy-coded data starting
    at ``position`` (stuffed 0xFF00 and restart markers belong to it),
    or -1 when the file ends first."""
    while True:
        position = data.find(b"\xff", position)
        if position < 0 or position + 1 >= len(data):
            return -1
        following = data[position + 1]
        if following == 0x00 or 0xD0 <= following <= 0xD7:
            position += 2
            continue
        if following == 0xFF:
            position += 1
            continue
        return position


def code_step(level: np.ndarray, encoding: str, tone: ToneCurve = SRGB) -> np.ndarray:
    """The linear size of one code step of an 8-bit file at linear
    ``level``, encoded by ``tone`` (zero for linear files, whose steps are
    negligible)."""
    level = np.asarray(level, dtype=float)
    if encoding != "srgb":
        return np.zeros_like(level)
    if not tone.is_srgb:
        return tone.code_step(level)
    value = srgb_encode(level)
    slope = np.where(value <= 0.04045, 1 / 12.92, 2.4 / 1.055 * ((value + 0.055) / 1.055) ** 1.4)
    result: np.ndarray = slope / 255
    return result


def write_photo(
    path: Path, linear: np.ndarray, tone: ToneCurve = SRGB, quality: int | None = None
) -> None:
    """Writes linear ``[0, 1]`` camera RGB as a camera would: 16-bit linear
    TIFF for ``.tif``/``.tiff``, 8-bit encoded by ``tone`` for
    ``.jpg``/``.png`` (a JPEG at ``quality``, by default OpenImageIO's 98),
    a 14-bit Bayer-mosaic RAW for ``.dng`` (:func:`calibration.sim.dng.write_dng`)."""
    from portray.imageio import write_image

    linear = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    suffix = path.suffix.lower()
    if suffix == ".dng":
        from calibration.sim.dng import write_dng

        write_dng(path, linear)
    elif suffix in (".tif", ".tiff"):
        write_image(path, np.round(linear * 65535).astype(np.uint16))
    elif suffix in (".jpg", ".jpeg", ".png"):
        codes = np.round(np.clip(tone.encode(linear), 0.0, 1.0) * 255).astype(np.uint8)
        attributes = {"Compression": f"jpeg:{quality}"} if quality and suffix != ".png" else None
        write_image(path, codes, attributes)
    else:
        raise ValueError(f"{path}: photographs are written as .tif, .jpg, .png or .dng")
