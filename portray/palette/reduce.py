"""``portray dither`` and ``portray mclut`` as one library function: a
picture reduced to 8-bit indices and a colour table, read and written a
band of rows at a time (docs/streaming.md, "Reading pictures"): ordered
dithering needs only each band's rows, median cut a first pass that
counts colours (:class:`ColourCounts`) and a second that maps them, and
error diffusion the error carried into the next row (:class:`BandDiffusion`).
The files are the same bytes as the whole-picture functions
(:func:`ordered_dither`, :func:`median_cut`, :func:`diffused_dither`,
:func:`write_indexed`) give."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from portray.atomic import atomic_group
from portray.display import DeviceProfile, DisplayOptions
from portray.palette.dither import LEVELS, dither_palette, ordered_dither
from portray.palette.indexed import TABLE_ENTRIES, indexed_paths, indexed_stream, table_of
from portray.palette.mapping import BandDiffusion, nearest
from portray.palette.median_cut import ColourCounts, palette_of_counts
from portray.picture_bands import PictureBands, made_picture, write_picture_bands
from portray.pictures import Picture, device_codes

METHODS = ("dither", "mclut")


@dataclass(frozen=True)
class Reduced:
    """What :func:`reduce_picture` wrote, and how many table entries the
    picture uses."""

    written: list[Path]
    used: int


def reduce_picture(
    picture: PictureBands,
    name: Path,
    method: str,
    profile: DeviceProfile,
    options: DisplayOptions,
    colors: int = TABLE_ENTRIES,
    diffusion: bool = False,
    run_length: bool = False,
    preview: Path | None = None,
    rows: int | None = None,
) -> Reduced:
    """Reduces ``picture`` for ``profile`` with DITHER's fixed palette
    (``method="dither"``) or MCLUT's median cut of ``colors`` entries, and
    writes ``NAME.idx`` and ``NAME.clut`` (and, with ``preview``, the
    picture the frame buffer would show), all or nothing; bands of ``rows``
    rows (:meth:`~portray.picture_bands.PictureBands.bands`).

    Examples
    --------
    >>> import tempfile
    >>> from portray.display import load_profile
    >>> from portray.imageio import write_image
    >>> from portray.picture_bands import open_picture
    >>> folder = Path(tempfile.mkdtemp())
    >>> write_image(folder / "in.png", np.arange(48, dtype=np.uint8).reshape(4, 4, 3))
    >>> srgb = load_profile("srgb")
    >>> picture = open_picture(folder / "in.png", srgb)
    >>> done = reduce_picture(picture, folder / "out", "mclut", srgb, DisplayOptions(), colors=4)
    >>> [path.name for path in done.written], done.used
    (['out.idx', 'out.clut'], 4)
    """
    if method not in METHODS:
        raise ValueError(f"method {method!r}: expected one of {', '.join(METHODS)}")

    def codes_of(band: Picture) -> np.ndarray:
        return device_codes(band, profile, options, bits=8)

    if method == "dither":
        palette = dither_palette()
        table, used = table_of(palette), LEVELS**3
    else:
        # First pass: the colours; the second maps each band to them.
        counted = ColourCounts()
        for band in picture.bands(rows):
            counted.add(codes_of(band))
        palette = palette_of_counts(counted, colors)
        table, used = table_of(palette), len(palette)
    if diffusion:
        # The error runs on from band to band.
        diffused = BandDiffusion(picture.width, palette)

        def indices_of(codes: np.ndarray, top: int) -> np.ndarray:
            return diffused.indices(codes)

    elif method == "dither":

        def indices_of(codes: np.ndarray, top: int) -> np.ndarray:
            return ordered_dither(codes, profile, first_row=top).indices

    else:

        def indices_of(codes: np.ndarray, top: int) -> np.ndarray:
            result: np.ndarray = nearest(codes, palette).astype(np.uint8)
            return result

    with (
        atomic_group() as files,
        indexed_stream(name, picture.width, picture.height, table, run_length, files) as index,
    ):

        def shown() -> Iterator[Picture]:
            top = 0
            for band in picture.bands(rows):
                codes = codes_of(band)
                indices = indices_of(codes, top)
                index.write(indices)
                top += len(codes)
                yield Picture(codes=table[indices], bits=8, profile=profile)

        written = list(indexed_paths(name))
        if preview is None:
            for _ in shown():
                pass
        else:
            first = Picture(bits=8, profile=profile)
            written += write_picture_bands(
                preview,
                made_picture(picture.width, picture.height, first, shown()),
                profile,
                explicit_display=True,
                options=options,
                group=files,
            )
    return Reduced(written, used)
