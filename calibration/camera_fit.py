"""Characterising the camera from its photograph of a ColorChecker: the
chart found and verified by :mod:`calibration.chart`, each patch sampled
in the linear photograph itself, and a 3 x 3 matrix from camera RGB to XYZ
fitted by least squares and refined on CIEDE2000 against the chart's
reference colours under the same light.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from calibration import spectra

FORMS = ("linear", "root-polynomial-2", "thin-plate")


def model_terms(rgb: np.ndarray, form: str) -> np.ndarray:
    """The terms a camera model combines: R, G, B, and for the degree-2
    root-polynomial form (Finlayson, Mackiewicz and Hurlbert 2015) also
    sqrt(RG), sqrt(GB), sqrt(RB), which keep the model exposure-invariant."""
    r, g, b = np.maximum(np.asarray(rgb, dtype=float), 0.0).T
    if form == "linear":
        return np.stack([r, g, b], axis=1)
    if form == "root-polynomial-2":
        return np.stack([r, g, b, np.sqrt(r * g), np.sqrt(g * b), np.sqrt(r * b)], axis=1)
    raise ValueError(f"camera model {form!r}: expected one of {', '.join(FORMS)}")


@dataclass(frozen=True)
class CameraModel:
    """Camera RGB (linear, white-balanced) to XYZ on the light box:
    ``XYZ = matrix . terms(RGB)``."""

    matrix: np.ndarray  # (3, terms); unused by the thin-plate form
    fit_mean_delta_e: float
    fit_max_delta_e: float
    form: str = "linear"
    spline: Any = None  # the thin-plate form's interpolator

    def xyz(self, rgb: np.ndarray) -> np.ndarray:
        rgb = np.atleast_2d(np.asarray(rgb, dtype=float))
        if self.form == "thin-plate":
            result: np.ndarray = self.spline(np.cbrt(np.maximum(rgb, 0.0))) ** 3
            return result
        result = model_terms(rgb, self.form) @ self.matrix.T
        return result


def read_colorchecker(photo: np.ndarray, name: str, encoding: str = "linear") -> np.ndarray:
    """The 24 patches' robust means ``(24, 3)`` in the photograph's linear
    values, in the chart's order (dark skin first), from the verified
    registration of :func:`calibration.chart.find_chart`."""
    from calibration.chart import find_chart

    reading: np.ndarray = find_chart(photo, name, encoding).patches
    return reading


def reference_xyz() -> np.ndarray:
    """The chart's XYZ on the light box (Y = 1 for a perfect white)."""
    _, reflectances = spectra.colorchecker()
    return spectra.xyz_under_light_box(reflectances)


def fit_camera(camera_rgb: np.ndarray, xyz: np.ndarray, form: str = "linear") -> CameraModel:
    """See :func:`fit_camera_model`."""
    if form == "thin-plate":
        return _fit_thin_plate(camera_rgb, xyz)
    return fit_camera_model(camera_rgb, xyz, form)


def _fit_thin_plate(camera_rgb: np.ndarray, xyz: np.ndarray) -> CameraModel:
    """A smoothing thin-plate spline from cube-root camera RGB to cube-root
    XYZ: for one film's three dyes the camera's three channels determine
    the colour, but not linearly; hundreds of that film's colours (a
    transparency target) pin the mapping down."""
    from scipy.interpolate import RBFInterpolator

    from calibration.colour_science import colour as _colour

    colour = _colour()
    spline = RBFInterpolator(
        np.cbrt(np.maximum(camera_rgb, 0.0)),
        np.cbrt(np.maximum(xyz, 0.0)),
        kernel="thin_plate_spline",
        smoothing=1e-3,
    )
    model = CameraModel(np.zeros((3, 3)), 0.0, 0.0, "thin-plate", spline)
    white = spectra.light_box_white()
    white_xy = white[:2] / white.sum()
    delta = colour.delta_E(
        colour.XYZ_to_Lab(model.xyz(camera_rgb), illuminant=white_xy),
        colour.XYZ_to_Lab(xyz, illuminant=white_xy),
        method="CIE 2000",
    )
    return replace(model, fit_mean_delta_e=float(delta.mean()), fit_max_delta_e=float(delta.max()))


def fit_camera_model(camera_rgb: np.ndarray, xyz: np.ndarray, form: str = "linear") -> CameraModel:
    """The model's matrix from least squares, refined on CIEDE2000. Fit
    the root-polynomial form only on many colours (a transparency target
    of hundreds of patches): on the ColorChecker's 24 it over-fits."""
    from calibration.colour_science import colour as _colour

    colour = _colour()
    from scipy.optimize import least_squares

    white = spectra.light_box_white()
    white_xy = white[:2] / white.sum()
    terms = model_terms(camera_rgb, form)
    matrix = np.linalg.lstsq(terms, xyz, rcond=None)[0].T
    reference_lab = colour.XYZ_to_Lab(xyz, illuminant=white_xy)

    def errors(parameters: np.ndarray) -> np.ndarray:
        lab = colour.XYZ_to_Lab(terms @ parameters.reshape(3, -1).T, illuminant=white_xy)
        result: np.ndarray = colour.delta_E(lab, reference_lab, method="CIE 2000")
        return result

    refined = least_squares(errors, matrix.ravel(), max_nfev=150, x_scale="jac").x.reshape(3, -1)
    delta = errors(refined.ravel())
    return CameraModel(refined, float(delta.mean()), float(delta.max()), form)
