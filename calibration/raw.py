"""Camera RAW photographs (DNG and the makers' CR2, CR3, NEF, ARW, RAF,
ORF, RW2), read through LibRaw (rawpy) as linear camera RGB: the black
level subtracted and the white level scaled to 1, no white balance, no
brightening, no gamma, demosaiced at full size and turned as the camera's
own JPEG would be, with saturated photosites marked at the white level.

What a file is comes from its first bytes (:func:`raw_format`); a RAW's
structure is checked before LibRaw reads it, so that a file cut short is
refused as such (:func:`structure_problem`). rawpy is imported only when
a RAW file is read."""

from __future__ import annotations

import io
import struct
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from calibration.geometry import MeasurementError

if TYPE_CHECKING:
    import rawpy

RAW_SUFFIXES = (".dng", ".cr2", ".cr3", ".nef", ".arw", ".raf", ".orf", ".rw2")

# TIFF's headers: byte order and the magic number. Olympus (ORF) and
# Panasonic (RW2) change the magic; the rest are TIFF files.
_TIFF_MAGIC = {
    b"II*\x00": "<",
    b"MM\x00*": ">",
    b"IIRO": "<",
    b"IIRS": "<",
    b"MMOR": ">",
    b"IIU\x00": "<",
}
_MAKER_MAGIC = {b"IIRO": "ORF", b"IIRS": "ORF", b"MMOR": "ORF", b"IIU\x00": "RW2"}
_RAF_MAGIC = b"FUJIFILMCCD-RAW"

# Tags read of a TIFF-based RAW.
_COMPRESSION, _PHOTOMETRIC = 259, 262
_STRIP_OFFSETS, _STRIP_BYTES = 273, 279
_TILE_OFFSETS, _TILE_BYTES = 324, 325
_JPEG_OFFSET, _JPEG_BYTES = 513, 514
_SUB_IFDS, _EXIF_IFD, _DNG_VERSION = 330, 34665, 50706
# Photometric CFA and LinearRaw; the makers' own raw compressions (Sony's
# ARW, Nikon's NEF and its older ones).
_RAW_PHOTOMETRIC = {32803, 34892}
_RAW_COMPRESSION = {32767, 32769, 32770, 34713}
# Bytes per value of TIFF's field types.
_TYPE_SIZES = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 6: 1, 7: 1, 8: 2, 9: 4, 10: 8, 11: 4, 12: 8, 13: 4}
_MOST_IFDS = 64


class _Tiff:
    """A TIFF's image file directories, walked without trusting a byte:
    every offset is checked against the file's length (``problem`` says
    what ran past the end), loops and absurd counts are refused."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.order = _TIFF_MAGIC[data[:4]]
        self.problem = ""
        self.ifds: list[dict[int, tuple[int, ...]]] = []
        self.extents: list[tuple[int, int]] = []  # (offset, length) of the data IFDs point to
        self._walk()

    def _unpack(self, kind: str, offset: int, count: int = 1) -> tuple[int, ...]:
        size = struct.calcsize(kind) * count
        if offset < 0 or offset + size > len(self.data):
            raise _PastTheEnd(offset)
        return struct.unpack_from(f"{self.order}{count}{kind}", self.data, offset)

    def _walk(self) -> None:
        try:
            (first,) = self._unpack("I", 4)
            chain = [first]
            seen: set[int] = set()
            while chain:
                offset = chain.pop(0)
                if offset == 0 or offset in seen:
                    continue
                if len(seen) >= _MOST_IFDS:
                    self.problem = "too many image directories"
                    return
                seen.add(offset)
                entries, following = self._directory(offset)
                self.ifds.append(entries)
                chain.append(following)
                chain += entries.get(_SUB_IFDS, ())
                chain += entries.get(_EXIF_IFD, ())[:1]
        except _PastTheEnd as error:
            self.problem = (
                f"premature end of the file: a directory at byte {error.offset} runs past it"
            )
            return
        for offset, length in self.extents:
            if offset + length > len(self.data):
                self.problem = (
                    f"premature end of the file: {length} bytes at byte {offset} run past its end"
                )
                return

    def _directory(self, offset: int) -> tuple[dict[int, tuple[int, ...]], int]:
        (count,) = self._unpack("H", offset)
        entries: dict[int, tuple[int, ...]] = {}
        for index in range(count):
            at = offset + 2 + 12 * index
            tag, kind, values = self._unpack("H", at)[0], *self._unpack("HI", at + 2, 1)
            size = _TYPE_SIZES.get(kind, 1) * values
            where = at + 8 if size <= 4 else self._unpack("I", at + 8)[0]
            if size > 4:
                self.extents.append((where, size))
            if tag in _WANTED and kind in (3, 4, 13) and values <= 1 << 16:
                entries[tag] = self._unpack("H" if kind == 3 else "I", where, values)
        (following,) = self._unpack("I", offset + 2 + 12 * count)
        for starts, lengths in _EXTENTS:
            if starts in entries and lengths in entries:
                self.extents += zip(entries[starts], entries[lengths], strict=False)
        return entries, following

    def is_raw(self) -> bool:
        """A RAW, not a plain TIFF: a DNG, or a directory of CFA data or
        of a maker's raw compression."""
        return any(
            _DNG_VERSION in ifd
            or set(ifd.get(_PHOTOMETRIC, ())) & _RAW_PHOTOMETRIC
            or set(ifd.get(_COMPRESSION, ())) & _RAW_COMPRESSION
            for ifd in self.ifds
        )


class _PastTheEnd(Exception):
    def __init__(self, offset: int) -> None:
        self.offset = offset


_EXTENTS = (
    (_STRIP_OFFSETS, _STRIP_BYTES),
    (_TILE_OFFSETS, _TILE_BYTES),
    (_JPEG_OFFSET, _JPEG_BYTES),
)
_WANTED = {
    _COMPRESSION,
    _PHOTOMETRIC,
    _SUB_IFDS,
    _EXIF_IFD,
    _DNG_VERSION,
    *(tag for pair in _EXTENTS for tag in pair),
}


def is_tiff(data: bytes) -> bool:
    """Whether ``data`` starts as a TIFF (or a maker's TIFF-based RAW).

    Examples
    --------
    >>> is_tiff(b"II*\\x00\\x08\\x00\\x00\\x00"), is_tiff(b"\\xff\\xd8\\xff")
    (True, False)
    """
    return data[:4] in _TIFF_MAGIC


def raw_format(data: bytes) -> str | None:
    """The RAW format ``data`` starts as (``"DNG"``, ``"CR2"``, ``"CR3"``,
    ``"RAF"``, ``"ORF"``, ``"RW2"``, or ``"TIFF-based RAW"`` for NEF, ARW
    and other makers' TIFFs of sensor data); ``""`` when it is not a RAW
    (a plain TIFF among them); ``None`` when a TIFF's directories are too
    damaged to tell.

    Examples
    --------
    >>> raw_format(b"FUJIFILMCCD-RAW 0201"), raw_format(b"\\x89PNG\\r\\n\\x1a\\n")
    ('RAF', '')
    """
    if data.startswith(_RAF_MAGIC):
        return "RAF"
    if data[4:8] == b"ftyp" and data[8:12] == b"crx ":
        return "CR3"
    if data[:4] in _MAKER_MAGIC:
        return _MAKER_MAGIC[data[:4]]
    if not is_tiff(data):
        return ""
    if data[8:10] == b"CR":
        return "CR2"
    tiff = _Tiff(data)
    if tiff.is_raw():
        return "DNG" if any(_DNG_VERSION in ifd for ifd in tiff.ifds) else "TIFF-based RAW"
    return None if tiff.problem else ""


def structure_problem(data: bytes) -> str:
    """What is wrong with a RAW's structure, or ``""``: a TIFF-based RAW's
    directories, and the data they point to, must lie in the file; a
    CR3's boxes must fill it exactly; a RAF's parts must lie in it. A file
    cut short fails this wherever it was cut but in trailing padding.

    Examples
    --------
    >>> structure_problem(b"II*\\x00\\xff\\x00\\x00\\x00")
    'premature end of the file: a directory at byte 255 runs past it'
    """
    if is_tiff(data):
        return _Tiff(data).problem
    if data[4:8] == b"ftyp":
        return _boxes_problem(data)
    if data.startswith(_RAF_MAGIC):
        return _raf_problem(data)
    return "not a RAW photograph LibRaw knows by its first bytes"


def _boxes_problem(data: bytes) -> str:
    """ISO base media (CR3): top-level boxes, each ``size`` bytes, that end
    exactly at the end of the file."""
    position = 0
    while position < len(data):
        if position + 8 > len(data):
            return "premature end of the file inside a box header"
        size = int.from_bytes(data[position : position + 4], "big")
        if size == 1:
            if position + 16 > len(data):
                return "premature end of the file inside a box header"
            size = int.from_bytes(data[position + 8 : position + 16], "big")
        elif size == 0:  # the last box runs to the end
            return ""
        if size < 8:
            return f"corrupt box size {size} at byte {position}"
        if position + size > len(data):
            return f"premature end of the file: a box at byte {position} runs past it"
        position += size
    return ""


def _raf_problem(data: bytes) -> str:
    """Fujifilm RAF: the embedded JPEG, the CFA header and the CFA data,
    each an offset and a length in the header, lie in the file."""
    if len(data) < 108:
        return "premature end of the file inside the RAF header"
    for at in (84, 92, 100):
        offset, length = struct.unpack_from(">II", data, at)
        if offset + length > len(data):
            return f"premature end of the file: {length} bytes at byte {offset} run past its end"
    return ""


# How far a saturated photosite is marked, in pixels: the neighbours whose
# colours demosaicing reads from it. Measured for LibRaw's AHD on a noisy
# Bayer mosaic, a photosite raised by 0.7 of white changes its neighbours
# by up to 0.40, pixels 2 away by 0.065 and further ones (through AHD's
# choice of direction) by under 0.01. Marking 2 away already grows a
# clipped area enough to swallow the dark cells of an overexposed target's
# markers, and the photograph is then refused as showing no target rather
# than as overexposed. X-Trans, interpolated over 6 x 6 cells, is given
# one more (not measured: no X-Trans file is made here).
_BAYER_REACH, _XTRANS_REACH = 1, 2


def read_raw(path: Path, data: bytes) -> np.ndarray:
    """``(h, w, 3)`` float32 linear camera RGB of the RAW photograph
    ``data`` (read from ``path``, named in errors): ``(v - black) / (white -
    black)`` of each photosite, demosaiced (AHD), every pixel a saturated
    photosite reaches set to 1.0 in all channels so that clipping checks
    catch it. A damaged or cut-short file is a :class:`DamagedPhotoError`,
    one LibRaw cannot read or whose sensor is no RGB mosaic a
    :class:`MeasurementError`, each naming the photograph.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from calibration.sim.dng import write_dng
    >>> path = Path(tempfile.mkdtemp()) / "grey.dng"
    >>> write_dng(path, np.full((24, 32, 3), 0.25))
    >>> pixels = read_raw(path, path.read_bytes())
    >>> pixels.shape, bool(np.allclose(pixels, 0.25, atol=1e-4))
    ((24, 32, 3), True)
    """
    import rawpy

    from calibration.photo_errors import damaged_photo
    from portray.imageio import captured_stderr

    problem = structure_problem(data)
    if problem:
        raise damaged_photo(path, problem)
    try:
        # LibRaw reports damage it reads past (data cut short or corrupt
        # inside a compressed strip) only by printing it.
        with captured_stderr() as printed, rawpy.imread(io.BytesIO(data)) as raw:
            _check_mosaic(raw, path)
            rgb = raw.postprocess(
                demosaic_algorithm=rawpy.DemosaicAlgorithm.AHD,
                output_color=rawpy.ColorSpace.raw,
                output_bps=16,
                gamma=(1.0, 1.0),
                no_auto_bright=True,
                # LibRaw's default takes the picture's brightest value as the
                # white level when it is above 75% of it: a bright patch
                # would then read as white.
                adjust_maximum_thr=0.0,
                use_camera_wb=False,
                use_auto_wb=False,
                user_wb=[1.0, 1.0, 1.0, 1.0],
                highlight_mode=rawpy.HighlightMode.Clip,
            )
            saturated = _saturated(raw, rgb.shape[:2])
    except rawpy.LibRawFileUnsupportedError:
        raise MeasurementError(
            f"{path.name}: not a RAW photograph LibRaw {_libraw_version()} can read (a camera "
            "newer than it, or not a RAW); convert it to DNG (Adobe DNG Converter) or take "
            "16-bit TIFF photographs"
        ) from None
    except (rawpy.LibRawError, rawpy.NotSupportedError) as error:
        raise damaged_photo(path, _said(error)) from None
    complaint = _complaint("".join(printed))
    if complaint:
        raise damaged_photo(path, complaint)
    # LibRaw truncates each scaled value to its 16-bit code: half a code
    # puts a reading back in the middle of it (none below black or at white).
    # In place: a 24-megapixel photograph is 290 MB as float32.
    linear: np.ndarray = rgb.astype(np.float32)
    np.add(linear, 0.5, out=linear, where=(rgb > 0) & (rgb < 65535))
    linear /= np.float32(65535)
    linear[saturated] = 1.0
    return linear


def _libraw_version() -> str:
    import rawpy

    return ".".join(str(part) for part in rawpy.libraw_version)


def _said(error: Exception) -> str:
    """LibRaw's words for an error, without the bytes' b'...'."""
    text = str(error)
    if text.startswith(("b'", 'b"')) and text[-1:] == text[1]:
        text = text[2:-1]
    return f"LibRaw: {text.lower() or type(error).__name__}"


def _complaint(printed: str) -> str:
    """LibRaw's first printed line, without the file name it could not know
    (it reads from memory)."""
    line = next((line.strip() for line in printed.splitlines() if line.strip()), "")
    return f"LibRaw: {line.removeprefix('unknown file: ')}" if line else ""


def _check_mosaic(raw: rawpy.RawPy, path: Path) -> None:
    """Refuses sensors read other than as an RGB mosaic (a DNG already
    demosaiced, a monochrome back, a CMYG or Foveon sensor)."""
    import rawpy

    try:
        mosaic = raw.raw_type == rawpy.RawType.Flat and raw.raw_pattern is not None
    except NotImplementedError:  # rawpy's word for a CFA layout it has no pattern of
        mosaic = False
    colours = raw.color_desc
    if not mosaic or raw.num_colors != 3 or set(colours) != set(b"RGB"):
        kind = "a mosaic" if mosaic else "no mosaic"
        raise MeasurementError(
            f"{path.name}: its sensor data is not an RGB Bayer or X-Trans mosaic ({kind} of "
            f"{raw.num_colors} colours, {colours.decode(errors='replace')}); take 16-bit "
            "TIFF photographs with this camera instead"
        )


def _saturated(raw: rawpy.RawPy, shape: tuple[int, int]) -> np.ndarray:
    """The output pixels ``shape`` that a saturated photosite reaches
    through demosaicing, turned as the output is."""
    import cv2

    photosites = raw.raw_image_visible
    white = np.full(photosites.shape, raw.white_level, dtype=np.int64)
    levels = raw.camera_white_level_per_channel
    if levels is not None and all(level > 0 for level in levels):
        # A camera's own white level per channel, where it gives one.
        white = np.minimum(white, np.asarray(levels)[raw.raw_colors_visible])
    sites = (photosites >= white).astype(np.uint8)
    pattern = raw.raw_pattern
    reach = _BAYER_REACH if pattern is None or pattern.shape[0] <= 2 else _XTRANS_REACH
    window = np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)
    reached = cv2.dilate(sites, window)
    flip = raw.sizes.flip
    # LibRaw's output pixel (row, column) is the picture's pixel found by
    # swapping the two (flip bit 4), then mirroring rows (2), columns (1).
    height, width = (shape[1], shape[0]) if flip & 4 else shape
    if reached.shape != (height, width):
        # Stretched pixels or a turned sensor (some Fujifilm): scaled.
        reached = cv2.resize(reached, (width, height), interpolation=cv2.INTER_NEAREST)
    if flip & 2:
        reached = reached[::-1]
    if flip & 1:
        reached = reached[:, ::-1]
    if flip & 4:
        reached = reached.T
    turned: np.ndarray = reached.astype(bool)
    return turned
