"""A picture read a band of rows at a time, for the commands that take one
(``portray convert``; docs/streaming.md, "Reading pictures").

The bands are what :func:`portray.pictures.read_picture` gives, cut into
rows: the same values, read from the file as they are needed rather than
all at once, and as strictly (any error or warning of the decoder refuses
the file, whichever band it comes in). OpenEXR, TIFF and JPEG are read
band by band; OpenImageIO's PNG reader decodes the whole image on its
first row, so a PNG costs its own codes once. LIBIMG and indexed pictures
are frame-buffer pictures, read whole and handed out in bands.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from portray.display import EQUAL_ENERGY_WHITE, DeviceProfile, DisplayOptions
from portray.errors import PortrayError
from portray.imageio import XYZ_CHROMATICITIES
from portray.pictures import (
    DEFAULT_OPTIONS,
    REC709_CHROMATICITIES,
    Picture,
    linear_profile,
    read_picture,
)

if TYPE_CHECKING:
    from portray.atomic import AtomicGroup


# A band's pixels by default: the display pipeline holds about 100 bytes
# a pixel in float64 on the way (32 rows of an 8192-wide picture: 25 MiB).
BAND_PIXELS = 1 << 18


@dataclass(frozen=True)
class PictureBands:
    """A picture's size, form and metadata, and its bands (:meth:`bands`).

    ``first`` is a band-less :class:`~portray.pictures.Picture` holding
    what every band shares: its white and attributes, or its bits and
    profile."""

    path: Path
    width: int
    height: int
    first: Picture
    # For pictures read whole: the picture itself, cut on demand.
    whole: Picture | None = None
    # For OpenImageIO's formats: the channels in the file, and for linear
    # RGB (not XYZ) float pictures the matrix that makes a band XYZ.
    channels: int = 3
    matrix: np.ndarray | None = None
    # For a picture made band by band (:func:`made_picture`): its bands.
    made: Iterable[Picture] | None = None

    @property
    def is_scene_colour(self) -> bool:
        return self.first.xyz is not None

    def bands(self, rows: int | None = None) -> Iterator[Picture]:
        """The picture from the top, ``rows`` rows at a time (by default
        about :data:`BAND_PIXELS` pixels)."""
        rows = rows or max(1, BAND_PIXELS // max(self.width, 1))
        if self.made is not None:
            yield from self.made
            return
        if self.whole is not None:
            yield from _cut(self.whole, rows, self.height)
            return
        yield from self._read_bands(rows)

    def _read_bands(self, rows: int) -> Iterator[Picture]:
        from portray.imageio import ImageReadError, read_scanlines

        with read_scanlines(self.path) as read:
            for top in range(0, self.height, rows):
                bottom = min(top + rows, self.height)
                pixels = read(top, bottom)
                if pixels.shape != (bottom - top, self.width, self.channels):
                    raise ImageReadError(self.path, "rows missing from the file")
                yield self._band(pixels)

    def _band(self, pixels: np.ndarray) -> Picture:
        # As read_picture makes the whole picture, band by band.
        if pixels.shape[2] < 3:
            pixels = np.repeat(pixels[..., :1], 3, axis=2)
        pixels = pixels[..., :3]
        first = self.first
        if first.xyz is not None:
            if not np.all(np.isfinite(pixels)):
                raise PortrayError(f"{self.path}: the image holds NaN or infinite values")
            xyz = pixels.astype(float)
            if self.matrix is not None:
                xyz = xyz @ self.matrix.T
            return replace(first, xyz=xyz)
        scale = (1 << first.bits) - 1
        codes = np.round(np.clip(pixels, 0.0, 1.0) * scale).astype(
            np.uint16 if first.bits == 16 else np.uint8
        )
        return replace(first, codes=codes)


def open_picture(path: Path, source_display: DeviceProfile) -> PictureBands:
    """The picture at ``path`` to be read in bands; code values are taken
    as ``source_display``'s, as :func:`portray.pictures.read_picture` takes
    them.

    Examples
    --------
    >>> import tempfile
    >>> from portray.display import load_profile
    >>> from portray.imageio import write_image
    >>> path = Path(tempfile.mkdtemp()) / "ramp.png"
    >>> write_image(path, np.arange(30, dtype=np.uint8).reshape(5, 2, 3))
    >>> picture = open_picture(path, load_profile("srgb"))
    >>> [band.codes.shape for band in picture.bands(rows=2)]
    [(2, 2, 3), (2, 2, 3), (1, 2, 3)]
    """
    from portray.imageio import read_header
    from portray.inputs import checked_input, checked_name
    from portray.libimg import CHANNEL_SUFFIXES, channel_paths

    path = checked_name(path, "a picture")
    libimg = path.suffix in CHANNEL_SUFFIXES or (
        path.suffix == "" and os.path.exists(channel_paths(path)[0])
    )
    if libimg or path.suffix in (".idx", ".clut"):
        whole = read_picture(path, source_display)
        assert whole.codes is not None
        height, width = whole.codes.shape[:2]
        return PictureBands(path, width, height, replace(whole, codes=None), whole)
    path = checked_input(path, "the picture")
    width, height, channels, pixel_type, attributes = read_header(path)
    matrix = None
    if pixel_type in ("float", "half", "double"):
        chromaticities = tuple(attributes.get("chromaticities", REC709_CHROMATICITIES))
        white = EQUAL_ENERGY_WHITE
        if not np.allclose(chromaticities, XYZ_CHROMATICITIES, atol=1e-6):
            profile = linear_profile(chromaticities, str(path))
            matrix, white = profile.rgb_to_xyz_matrix(), profile.white_xyz
        first = Picture(xyz=np.zeros((0, width, 3)), white=white, attributes=attributes)
    else:
        bits = 16 if pixel_type in ("uint16", "int16") else 8
        first = Picture(bits=bits, profile=source_display, attributes=attributes)
    return PictureBands(path, width, height, first, None, channels, matrix)


def made_picture(width: int, height: int, first: Picture, bands: Iterable[Picture]) -> PictureBands:
    """A picture of ``width`` x ``height`` made band by band as ``bands``
    come (each like ``first``, with its rows), for
    :func:`write_picture_bands`: an indexed picture's preview, say."""
    return PictureBands(Path(), width, height, first, made=bands)


def _cut(picture: Picture, rows: int, height: int) -> Iterator[Picture]:
    for top in range(0, height, rows):
        if picture.xyz is not None:
            yield replace(picture, xyz=picture.xyz[top : top + rows])
        else:
            assert picture.codes is not None
            yield replace(picture, codes=picture.codes[top : top + rows])


def write_picture_bands(
    path: Path,
    picture: PictureBands,
    profile: DeviceProfile,
    explicit_display: bool,
    options: DisplayOptions = DEFAULT_OPTIONS,
    run_length: bool = False,
    attributes: dict[str, Any] | None = None,
    group: AtomicGroup | None = None,
    rows: int | None = None,
) -> list[Path]:
    """Writes ``picture`` for ``profile`` as :func:`portray.pictures.write_picture`
    writes it whole (the same file, byte for byte), reading and writing a
    band (of ``rows`` rows: :meth:`PictureBands.bands`) at a time; returns
    the files written.

    Examples
    --------
    >>> import tempfile
    >>> from portray.display import load_profile
    >>> from portray.imageio import write_image
    >>> folder = Path(tempfile.mkdtemp())
    >>> write_image(folder / "in.png", np.arange(30, dtype=np.uint8).reshape(5, 2, 3))
    >>> srgb = load_profile("srgb")
    >>> picture = open_picture(folder / "in.png", srgb)
    >>> write_picture_bands(folder / "out.tif", picture, srgb, False) == [folder / "out.tif"]
    True
    """
    from portray.pictures import (
        check_output_name,
        device_codes,
        output_bits,
        write_code_bands,
        write_xyz_bands,
    )

    check_output_name(path)
    size = (picture.width, picture.height)
    if picture.is_scene_colour or output_bits(path) == 0:
        white = picture.first.to_xyz()[1] if picture.is_scene_colour else None
        if white is None:
            assert picture.first.profile is not None
            white = picture.first.profile.white_xyz
        bands = (band.to_xyz()[0] for band in picture.bands(rows))
        return write_xyz_bands(
            path,
            bands,
            size,
            white,
            profile,
            explicit_display,
            options,
            run_length,
            attributes,
            group,
        )
    bits = output_bits(path)
    coded = (device_codes(band, profile, options, bits) for band in picture.bands(rows))
    return write_code_bands(path, coded, size, profile, options, run_length, attributes, group)
