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
