"""MCLUT (report section 2.3): Heckbert's median-cut choice of the colours
that best represent a picture (Heckbert, "Color image quantization for
frame buffer display", SIGGRAPH 1982), then each pixel mapped to its
nearest chosen colour, optionally with Floyd-Steinberg error diffusion.

The colours are counted exactly (24 bits, not Heckbert's 15-bit
pre-quantised histogram), so a picture of at most 256 colours keeps them
all and comes out exactly. Otherwise, starting from one box around all the
colours, the box whose pixel count times longest side is largest is
shrunk to its colours and cut across that side at the pixel-weighted
median, until there are as many boxes as entries wanted; each box gives
the pixel-weighted mean of its colours. Weighing by the side as well as
the count keeps a large flat area (many pixels, a few shades) from taking
entries that a small colourful one needs.
"""

from __future__ import annotations

import heapq

import numpy as np

from portray.palette.indexed import TABLE_ENTRIES, IndexedImage, table_of
from portray.palette.mapping import diffuse, nearest

# Distinct colours counted in sorted arrays up to this many; beyond, in a
# table of all 2^24 colours (128 MiB), where adding a band costs its own
# colours rather than a merge of everything counted so far.
SPARSE_COLOURS = 1 << 20


class ColourCounts:
    """How many pixels of each colour a picture has, counted a band at a
    time (:meth:`add`): all median cut needs of the picture.

    >>> counts = ColourCounts()
    >>> counts.add(np.array([[[1, 2, 3], [1, 2, 3]]], np.uint8))
    >>> counts.add(np.array([[[0, 0, 0]]], np.uint8))
    >>> colors, numbers = counts.table()
    >>> colors.tolist(), numbers.tolist()
    ([[0, 0, 0], [1, 2, 3]], [1, 2])
    """

    def __init__(self) -> None:
        self._packed = np.zeros(0, dtype=np.int64)
        self._counts = np.zeros(0, dtype=np.int64)
        self._dense: np.ndarray | None = None

    def add(self, codes: np.ndarray) -> None:
        """Counts the colours of ``(..., 3)`` uint8 codes."""
        flat = np.asarray(codes, dtype=np.uint8).reshape(-1, 3).astype(np.int64)
        packed = (flat[:, 0] << 16) | (flat[:, 1] << 8) | flat[:, 2]
        unique, counts = np.unique(packed, return_counts=True)
        if self._dense is not None:
            self._dense[unique] += counts
            return
        merged, where = np.unique(np.concatenate([self._packed, unique]), return_inverse=True)
        total = np.zeros(len(merged), dtype=np.int64)
        np.add.at(total, where, np.concatenate([self._counts, counts]))
        self._packed, self._counts = merged, total
        if len(merged) > SPARSE_COLOURS:
            self._dense = np.zeros(1 << 24, dtype=np.int64)
            self._dense[merged] = total
            self._packed = self._counts = np.zeros(0, dtype=np.int64)

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """The colours ``(n, 3)`` in packed order and their pixel counts."""
        if self._dense is not None:
            unique = np.flatnonzero(self._dense).astype(np.int64)
            counts = self._dense[unique]
        else:
            unique, counts = self._packed, self._counts
        colors = np.stack([(unique >> 16) & 255, (unique >> 8) & 255, unique & 255], axis=-1)
        return colors, counts


def median_cut_palette(codes: np.ndarray, entries: int = TABLE_ENTRIES) -> np.ndarray:
    """Up to ``entries`` colours (uint8 ``(n, 3)``) for ``(..., 3)`` uint8 codes."""
    counted = ColourCounts()
    counted.add(codes)
    return palette_of_counts(counted, entries)


def palette_of_counts(counted: ColourCounts, entries: int = TABLE_ENTRIES) -> np.ndarray:
    """Up to ``entries`` colours (uint8 ``(n, 3)``) for a picture's
    colour counts: what :func:`median_cut_palette` gives the picture."""
    if not 1 <= entries <= TABLE_ENTRIES:
        raise ValueError(f"1 to {TABLE_ENTRIES} entries, not {entries}")
    colors, counts = counted.table()
    if len(colors) <= entries:
        return colors.astype(np.uint8)

    # Boxes are index ranges of one array of colours, reordered in place
    # as boxes are cut; the heap is keyed by -(count x longest side).
    order = np.arange(len(colors))
    boxes: list[tuple[float, int, int, int]] = []
    serial = 0

    def push(start: int, end: int) -> None:
        nonlocal serial
        members = colors[order[start:end]]
        side = (members.max(axis=0) - members.min(axis=0)).max()
        weight = float(counts[order[start:end]].sum()) * float(side)
        # Boxes of one colour cannot be cut: they sort last, with weight 0.
        heapq.heappush(boxes, (-weight, serial, start, end))
        serial += 1

    push(0, len(colors))
    while len(boxes) < entries:
        weight, _, start, end = heapq.heappop(boxes)
        if weight == 0:
            heapq.heappush(boxes, (weight, serial, start, end))
            break
        members = order[start:end]
        member_colors = colors[members]
        axis = int(np.argmax(member_colors.max(axis=0) - member_colors.min(axis=0)))
        ranked = members[np.argsort(member_colors[:, axis], kind="stable")]
        cumulative = np.cumsum(counts[ranked])
        # The pixel-weighted median, kept off the ends so both halves exist.
        cut = int(np.searchsorted(cumulative, cumulative[-1] / 2.0))
        cut = min(max(cut + 1, 1), len(ranked) - 1)
        order[start:end] = ranked
        push(start, start + cut)
        push(start + cut, end)

    palette = []
    for _, _, start, end in sorted(boxes, key=lambda box: (box[2], box[3])):
        members = order[start:end]
        weights = counts[members].astype(float)
        mean = (colors[members] * weights[:, None]).sum(axis=0) / weights.sum()
        palette.append(np.round(mean))
    result: np.ndarray = np.clip(np.array(palette), 0, 255).astype(np.uint8)
    return result


def median_cut(
    codes: np.ndarray, entries: int = TABLE_ENTRIES, diffusion: bool = False
) -> IndexedImage:
    """MCLUT: the median-cut palette of ``(height, width, 3)`` uint8 codes
    and every pixel mapped to it (nearest entry, or error diffusion)."""
    codes = np.asarray(codes, dtype=np.uint8)
    palette = median_cut_palette(codes, entries)
    indices = diffuse(codes, palette) if diffusion else nearest(codes, palette).astype(np.uint8)
    return IndexedImage(indices, table_of(palette), len(palette))
