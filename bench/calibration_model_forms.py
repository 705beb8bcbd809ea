"""Which form of display model can describe the simulated film recorder
accurately enough for calibration (issue 7: mean ΔE00 <= 1.0, max <= 3.0 on
colours the fit never sees)? Ground truth: the recorder model's projected
slide XYZ (no camera, no noise), CIELAB relative to the slide's white.

Forms compared:
* shaper and matrix: per-channel monotone PCHIP curves (17 knots), a 3x3
  matrix and an offset, all optimised on ΔE00 over 451 fitting colours;
* a 3-D table of the device measured on an n^3 grid of code values,
  interpolated trilinearly in cube-root XYZ.

Usage: python bench/calibration_model_forms.py   (needs colour-science and scipy)
"""

from __future__ import annotations

import numpy as np
from machine import describe_machine  # bench/ is on sys.path when run as a script


def slide_xyz(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """XYZ of the projected slide for ``(n, 3)`` code values, and its white."""
    from recorder.sim.physics import flat_patch_densities
    from recorder.sim.roll import projected_slide

    xyz, white = projected_slide(flat_patch_densities(np.asarray(codes))[:, None, :])
    return xyz.reshape(-1, 3), white


def main() -> None:
    import colour
    from scipy.interpolate import PchipInterpolator, RegularGridInterpolator
    from scipy.optimize import least_squares

    print(f"machine: {describe_machine()}")
    generator = np.random.default_rng(0)
    steps = np.round(np.linspace(0, 255, 17))
    ramps = [[v if c == channel else 0 for c in range(3)] for channel in range(3) for v in steps]
    fitting = np.vstack([generator.integers(0, 256, (400, 3)), ramps, [[v, v, v] for v in steps]])
    verification = generator.integers(20, 236, (24, 3))
    unseen = generator.integers(0, 256, (500, 3))
    fit_xyz, white = slide_xyz(fitting)
    truth = {"verification (24)": slide_xyz(verification)[0], "random (500)": slide_xyz(unseen)[0]}
    codes = {"verification (24)": verification, "random (500)": unseen}
    white_xy = white[:2] / white.sum()

    def delta(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        lab = colour.XYZ_to_Lab
        result: np.ndarray = colour.delta_E(
            lab(a, illuminant=white_xy), lab(b, illuminant=white_xy), method="CIE 2000"
        )
        return result

    knots = steps / 255

    def shaper_matrix(params: np.ndarray, rgb: np.ndarray) -> np.ndarray:
        matrix, offset = params[:9].reshape(3, 3), params[9:12]
        curves = []
        for channel in range(3):
            rises = np.exp(params[12 + 16 * channel : 12 + 16 * (channel + 1)])
            values = np.concatenate([[0.0], np.cumsum(rises)])
            curves.append(PchipInterpolator(knots, values / values[-1])(rgb[:, channel] / 255))
        result: np.ndarray = np.stack(curves, 1) @ matrix.T + offset
        return result

    start_curves = (fitting / 255) ** 3
    start_matrix = np.linalg.lstsq(start_curves, fit_xyz, rcond=None)[0].T
    start = np.concatenate(
        [start_matrix.ravel(), np.zeros(3), np.tile(np.log(np.diff(knots**3) + 1e-4), 3)]
    )
    fitted = least_squares(
        lambda p: delta(shaper_matrix(p, fitting), fit_xyz), start, max_nfev=400
    ).x
    rows = []
    for name in truth:
        errors = delta(shaper_matrix(fitted, codes[name]), truth[name])
        rows.append(("shaper + matrix (451 patches)", name, errors))
    for n in (9, 11, 13):
        grid_values = np.round(np.linspace(0, 255, n))
        grid = np.stack(
            np.meshgrid(grid_values, grid_values, grid_values, indexing="ij"), -1
        ).reshape(-1, 3)
        table = RegularGridInterpolator(
            (grid_values,) * 3, np.cbrt(slide_xyz(grid)[0].reshape(n, n, n, 3))
        )
        for name in truth:
            errors = delta(table(codes[name]) ** 3, truth[name])
            rows.append((f"3-D table {n}^3 ({n**3} patches)", name, errors))
    print("form, test colours: mean / 95th percentile / max ΔE00")
    for form, name, errors in rows:
        p95 = np.percentile(errors, 95)
        print(f"  {form:32s} {name:18s} {errors.mean():5.2f} / {p95:5.2f} / {errors.max():5.2f}")


if __name__ == "__main__":
    main()
