"""Fitting the shaper-and-matrix model recovers a synthetic device's known
curves and matrix from its colours."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.fit import fit_shaper_matrix
from calibration.layout import grid_codes


def test_a_synthetic_device_is_recovered() -> None:
    matrix = np.array([[0.45, 0.35, 0.18], [0.23, 0.70, 0.07], [0.02, 0.12, 0.95]])
    gammas = np.array([2.4, 2.0, 2.6])
    black = np.array([0.004, 0.004, 0.005])
    codes = grid_codes(9)
    xyz = (codes / 255.0) ** gammas @ matrix.T + black
    white = xyz[np.argmax(codes.sum(axis=1))]
    model, delta = fit_shaper_matrix(codes, xyz / white[1], knots=9)
    assert delta.mean() < 0.05 and delta.max() < 0.3, (delta.mean(), delta.max())
    # The matrix up to the white's scale, the curves at their knots.
    assert model.matrix * white[1] == pytest.approx(matrix, abs=0.01)
    for channel in range(3):
        assert model.curves[channel] == pytest.approx(model.knots ** gammas[channel], abs=0.01)
