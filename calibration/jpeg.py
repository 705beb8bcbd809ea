"""A JPEG photograph decoded in floating point from its DCT coefficients.

A camera's JPEG engine removes the sensor noise that would otherwise
dither a flat patch's 8-bit codes: the patch comes out of an ordinary
decoder as one code, however finely its level was known, so the mean of
a patch is posterized to whole codes (about 1% of the level in the
highlights). The coefficients hold more than that: a block's DC term is
its mean to a quarter or an eighth of a code at the qualities cameras
use. Decoding them without the decoder's rounding (dequantize, an
orthonormal inverse DCT, chroma upsampled by the triangle filter libjpeg
uses, the JFIF YCbCr matrix) keeps the fraction, so that averages over a
patch resolve finer than a code (docs/calibration.md, "8-bit
photographs"; bench/calibration_jpeg.py measures it).

Only what libjpeg decodes the same way is taken: 8-bit Huffman-coded
(baseline, extended or progressive), three components in YCbCr. Anything
else (``None``) is read by the ordinary decoder. The file must already
have passed :func:`calibration.photos.read_strictly`: jpeglib's libjpeg
may end the process on a damaged file, and a strictly read one is whole.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

# Start-of-frame markers of Huffman-coded 8-bit JPEGs libjpeg reads to the
# same coefficients: baseline, extended sequential, progressive.
_HUFFMAN_FRAMES = (0xC0, 0xC1, 0xC2)
# Markers with no length field (start/end of image, restarts, TEM).
_STANDALONE = {0xD8, 0xD9, 0x01, *range(0xD0, 0xD8)}
# JFIF's full-range YCbCr to R'G'B' (ITU-R BT.601 coefficients).
_CR_TO_R, _CB_TO_G, _CR_TO_G, _CB_TO_B = 1.402, 0.344136, 0.714136, 1.772


def float_decodable(data: bytes) -> bool:
    """Whether a JPEG's frame is one this module decodes: 8-bit samples,
    Huffman coding (SOF0, SOF1 or SOF2), three components, and no Adobe
    marker saying the components are not YCbCr.

    >>> float_decodable(b"\\xff\\xd8\\xff\\xd9")
    False
    """
    position = 2
    adobe_transform = None
    while position + 4 <= len(data):
        if data[position] != 0xFF:
            return False
        marker = data[position + 1]
        if marker == 0xFF:
            position += 1
            continue
        if marker in _STANDALONE:
            return False
        length = int.from_bytes(data[position + 2 : position + 4], "big")
        segment = data[position + 4 : position + 2 + length]
        if marker == 0xEE and segment[:5] == b"Adobe" and len(segment) >= 12:
            adobe_transform = segment[11]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            precision = segment[0] if segment else 0
            components = segment[5] if len(segment) > 5 else 0
            return (
                marker in _HUFFMAN_FRAMES
                and precision == 8
                and components == 3
                and adobe_transform in (None, 1)
            )
        position += 2 + length
    return False


def decode_jpeg(path: Path) -> np.ndarray | None:
    """The photograph's R'G'B' codes as ``(h, w, 3)`` float32 in [0, 1]
    (code / 255, not rounded), or ``None`` when the file is not one
    :func:`float_decodable` accepts; a file libjpeg complains of is
    refused (:class:`calibration.photo_errors.DamagedPhotoError`).
    Rounded, the result is within a code or two of libjpeg's own decode
    (tests/calibration/test_jpeg_path.py); its patch means are not
    posterized.

    Examples
    --------
    >>> import tempfile, cv2
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> codes = np.full((16, 16, 3), (200, 120, 40), np.uint8)
    >>> _ = cv2.imwrite(str(folder / "flat.jpg"), codes, [cv2.IMWRITE_JPEG_QUALITY, 95])
    >>> decoded = decode_jpeg(folder / "flat.jpg")
    >>> decoded[8, 8] * 255  # the encoder's YCbCr, not rounded back to codes
    array([ 39.106  , 120.32519, 198.916  ], dtype=float32)
    >>> cv2.imread(str(folder / "flat.jpg"))[8, 8, ::-1].tolist()  # libjpeg rounds
    [39, 120, 199]
    """
    data = path.read_bytes()
    if not float_decodable(data):
        return None
    import jpeglib
    from scipy.fft import idctn

    from calibration.photo_errors import damaged_photo
    from portray.imageio import captured_stderr

    # jpeglib's libjpeg is stricter than OpenImageIO's and only prints what
    # it finds (extraneous bytes before a marker, say): that is damage too.
    with captured_stderr() as printed:
        jpeg = jpeglib.read_dct(str(path))
        coefficients = (jpeg.Y, jpeg.Cb, jpeg.Cr)
    problem = " ".join("".join(printed).split())
    if problem:
        raise damaged_photo(path, problem)
    factors = np.asarray(jpeg.samp_factor, dtype=int)  # (component, [vertical, horizontal])
    largest = factors.max(axis=0)
    height, width = int(jpeg.height), int(jpeg.width)
    planes = []
    for component, blocks in enumerate(coefficients):
        table = jpeg.qt[jpeg.quant_tbl_no[component]].astype(np.float64)
        # Dequantized, inverse-transformed, level-shifted: the samples
        # libjpeg would compute before rounding them.
        samples = idctn(blocks.astype(np.float64) * table, axes=(2, 3), norm="ortho") + 128.0
        # Each component's samples are limited to the 8-bit range, as
        # libjpeg limits them before converting colour.
        samples = np.clip(samples, 0.0, 255.0)
        rows, columns = samples.shape[:2]
        plane = samples.transpose(0, 2, 1, 3).reshape(rows * 8, columns * 8)
        # The component's own samples only (not the blocks' padding), as
        # libjpeg upsamples them, replicating the last row and column.
        vertical, horizontal = largest // factors[component]
        plane = plane[: -(-height // vertical), : -(-width // horizontal)]
        plane = _upsampled(plane, vertical, horizontal)
        planes.append(plane[:height, :width])
    luma, blue, red = planes[0], planes[1] - 128.0, planes[2] - 128.0
    rgb = np.stack(
        [
            luma + _CR_TO_R * red,
            luma - _CB_TO_G * blue - _CR_TO_G * red,
            luma + _CB_TO_B * blue,
        ],
        axis=-1,
    )
    # The codes a camera wrote are 0-255; overshoot past them is ringing.
    result: np.ndarray = np.clip(rgb / 255.0, 0.0, 1.0).astype(np.float32)
    return result


def _upsampled(plane: np.ndarray, vertical: int, horizontal: int) -> np.ndarray:
    """A subsampled chroma plane at full resolution, by the triangle
    filter of libjpeg's "fancy" upsampling (centred samples, as JFIF
    places them): linear interpolation between sample centres."""
    if vertical == 1 and horizontal == 1:
        return plane
    import cv2

    size = (plane.shape[1] * horizontal, plane.shape[0] * vertical)
    result: np.ndarray = cv2.resize(plane, size, interpolation=cv2.INTER_LINEAR)
    return result
