"""Device profiles as a 3-D table: the XYZ a device shows for a grid of
code values, for devices no shaper-and-matrix model describes (film, whose
dyes are subtractive and whose layers cross-talk; see
bench/calibration_model_forms.py). Forward by trilinear interpolation;
inverse by Newton's method on the interpolated table in cube-root XYZ,
started from the profile's approximate shaper-and-matrix answer."""

from __future__ import annotations

from typing import Any

import numpy as np

ITERATIONS = 12
STEP = 1e-3


def table_values(size: int, flat: tuple[float, ...]) -> np.ndarray:
    """``(size, size, size, 3)`` XYZ; index order red, green, blue."""
    return np.asarray(flat, dtype=float).reshape(size, size, size, 3)


def forward(codes: np.ndarray, values: np.ndarray) -> np.ndarray:
    """XYZ of code values in [0, 1] (``(..., 3)``), trilinear in the table."""
    size = values.shape[0]
    position = np.clip(np.asarray(codes, dtype=float), 0.0, 1.0) * (size - 1)
    low = np.minimum(np.floor(position).astype(np.int64), size - 2)
    fraction = position - low
    result = np.zeros((*position.shape[:-1], 3))
    for corner in range(8):
        offsets = [(corner >> axis) & 1 for axis in (2, 1, 0)]
        weight = np.ones(position.shape[:-1])
        index = []
        for axis, offset in enumerate(offsets):
            weight = weight * (fraction[..., axis] if offset else 1.0 - fraction[..., axis])
            index.append(low[..., axis] + offset)
        result += weight[..., None] * values[index[0], index[1], index[2]]
    return result


SEARCH_SIDE = 33


def _search_grid(values: np.ndarray) -> tuple[np.ndarray, Any]:
    """Codes on a 33^3 grid and a k-d tree of their cube-root XYZ."""
    key = values.tobytes()
    cached = _SEARCH.get(key)
    if cached is None:
        from scipy.spatial import cKDTree

        steps = np.linspace(0.0, 1.0, SEARCH_SIDE)
        codes = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), -1).reshape(-1, 3)
        cached = (codes, cKDTree(np.cbrt(np.maximum(forward(codes, values), 0.0))))
        _SEARCH.clear()
        _SEARCH[key] = cached
    return cached


_SEARCH: dict[bytes, tuple[np.ndarray, Any]] = {}


def inverse(xyz: np.ndarray, values: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Code values in [0, 1] whose XYZ is nearest ``xyz`` (``(..., 3)``),
    refined from ``start`` by damped Newton steps; colours outside the
    table's gamut end on its boundary."""
    shape = np.shape(xyz)
    target = np.cbrt(np.maximum(np.asarray(xyz, dtype=float).reshape(-1, 3), 0.0))

    def residual_of(candidate: np.ndarray) -> np.ndarray:
        result: np.ndarray = np.cbrt(np.maximum(forward(candidate, values), 0.0)) - target
        return result

    codes = np.clip(np.asarray(start, dtype=float).reshape(-1, 3), 0.0, 1.0)
    residual = residual_of(codes)
    # Start from the nearest of a fine grid of the table's colours where it
    # is nearer than the given start: Newton's method on a folded surface
    # needs a start in the right fold.
    fine_codes, tree = _search_grid(values)
    distance, nearest = tree.query(target)
    closer = distance**2 < (residual**2).sum(axis=1)
    codes = np.where(closer[:, None], fine_codes[nearest], codes)
    residual = residual_of(codes)
    for _ in range(ITERATIONS):
        jacobian = np.empty((len(codes), 3, 3))
        for axis in range(3):
            # One-sided steps, away from the end of the range.
            step = np.where(codes[:, axis] > 1.0 - STEP, -STEP, STEP)
            moved = codes.copy()
            moved[:, axis] += step
            jacobian[:, :, axis] = (residual_of(moved) - residual) / step[:, None]
        # Damping keeps flat regions (film's toe) from throwing the step far.
        normal = np.einsum("nki,nkj->nij", jacobian, jacobian) + 1e-4 * np.eye(3)
        gradient = np.einsum("nki,nk->ni", jacobian, residual)
        delta = np.linalg.solve(normal, gradient[..., None])[..., 0]
        # Backtracking: a step is taken only where it reduces the error.
        size = np.ones(len(codes))
        error = (residual**2).sum(axis=1)
        for _ in range(6):
            trial = np.clip(codes - size[:, None] * delta, 0.0, 1.0)
            trial_residual = residual_of(trial)
            better = (trial_residual**2).sum(axis=1) < error
            codes = np.where(better[:, None], trial, codes)
            residual = np.where(better[:, None], trial_residual, residual)
            error = np.where(better, (trial_residual**2).sum(axis=1), error)
            size = np.where(better, 0.0, size / 2)
            if not size.any():
                break
    result: np.ndarray = codes.reshape(shape)
    return result
