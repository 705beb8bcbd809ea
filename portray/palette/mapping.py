"""Pixels to palette entries, in the Rust core (per-pixel loops)."""

from __future__ import annotations

import numpy as np


def nearest(colors: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """The index of the nearest palette entry (code-value distance) for
    each colour of ``(..., 3)``."""
    from portray import _core

    colors = np.asarray(colors, dtype="<f4")
    flat = np.ascontiguousarray(colors.reshape(-1, 3))
    table = np.ascontiguousarray(np.asarray(palette, dtype="<f4"))
    result = np.frombuffer(_core.nearest_entries(flat.tobytes(), table.tobytes()), dtype=np.uint8)
    return result.reshape(colors.shape[:-1])


def diffuse(codes: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """Floyd-Steinberg error diffusion of ``(height, width, 3)`` code
    values onto ``palette`` (serpentine order); ``(height, width)`` indices."""
    from portray import _core

    codes = np.asarray(codes)
    height, width, _ = codes.shape
    pixels = np.ascontiguousarray(codes.astype("<f4"))
    table = np.ascontiguousarray(np.asarray(palette, dtype="<f4"))
    result = _core.error_diffusion(pixels.tobytes(), width, table.tobytes())
    indices: np.ndarray = np.frombuffer(result, dtype=np.uint8).reshape(height, width).copy()
    return indices


class BandDiffusion:
    """Floyd-Steinberg error diffusion of a picture of ``width`` pixels a
    row that comes a band of rows at a time, from the top: the error runs
    on from band to band, so the bands' indices are :func:`diffuse`'s of
    the whole picture.

    >>> palette = np.array([[0, 0, 0], [255, 255, 255]])
    >>> grey = np.full((4, 3, 3), 128, np.uint8)
    >>> diffusion = BandDiffusion(3, palette)
    >>> banded = np.vstack([diffusion.indices(grey[:1]), diffusion.indices(grey[1:])])
    >>> np.array_equal(banded, diffuse(grey, palette))
    True
    """

    def __init__(self, width: int, palette: np.ndarray) -> None:
        from portray import _core

        table = np.ascontiguousarray(np.asarray(palette, dtype="<f4"))
        self._diffusion = _core.ErrorDiffusion(width, table.tobytes())
        self._width = width

    def indices(self, codes: np.ndarray) -> np.ndarray:
        """The next rows' ``(rows, width)`` indices for their ``(rows, width, 3)`` codes."""
        codes = np.asarray(codes)
        pixels = np.ascontiguousarray(codes.astype("<f4"))
        result = self._diffusion.rows(pixels.tobytes())
        indices: np.ndarray = np.frombuffer(result, dtype=np.uint8)
        shaped: np.ndarray = indices.reshape(len(codes), self._width).copy()
        return shaped
