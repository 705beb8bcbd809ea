"""Full-colour pictures on 8-bit frame buffers with a colour lookup table
(report section 2.3): DITHER's fixed 216-colour palette and MCLUT's
median-cut palette, and the index-plus-table files they produce."""

from portray.palette.dither import diffused_dither, dither_palette, ordered_dither
from portray.palette.indexed import IndexedImage, read_indexed, write_indexed
from portray.palette.median_cut import (
    ColourCounts,
    median_cut,
    median_cut_palette,
    palette_of_counts,
)

__all__ = [
    "ColourCounts",
    "IndexedImage",
    "diffused_dither",
    "dither_palette",
    "median_cut",
    "median_cut_palette",
    "ordered_dither",
    "palette_of_counts",
    "read_indexed",
    "write_indexed",
]
