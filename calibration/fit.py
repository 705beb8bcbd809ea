"""Fitting a display model to measured colours: the shaper-and-matrix form
trusted display calibrators use, ``XYZ = M f(RGB) + black`` with monotone
per-channel curves ``f`` (PCHIP through knots) and a 3 x 3 ``M``, refined
on CIEDE2000. For film it is only the first approximation (see
bench/calibration_model_forms.py): the profile's 3-D table carries the
rest, and this fit gives the table profile its primaries, white, curves
and first guess."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from portray.display import DeviceProfile, ShaperMatrixProfile, Transfer


@dataclass(frozen=True)
class ShaperMatrix:
    knots: np.ndarray  # code values in [0, 1]
    curves: np.ndarray  # (3, knots): relative light, 0 to 1, increasing
    matrix: np.ndarray  # (3, 3), columns the primaries at full drive
    black: np.ndarray  # XYZ at code 0

    def xyz(self, codes01: np.ndarray) -> np.ndarray:
        from scipy.interpolate import PchipInterpolator

        light = np.stack(
            [
                PchipInterpolator(self.knots, self.curves[c])(np.clip(codes01[:, c], 0, 1))
                for c in range(3)
            ],
            axis=1,
        )
        result: np.ndarray = light @ self.matrix.T + self.black
        return result

    def to_profile(self, name: str, description: str, source: str) -> ShaperMatrixProfile:
        """The model as a profile: its primaries, white, black level and curves."""
        white = self.matrix.sum(axis=1) + self.black
        primaries = [(float(c[0] / c.sum()), float(c[1] / c.sum())) for c in self.matrix.T]
        transfers = tuple(
            Transfer(
                "table", table=tuple(float(v) for v in _table_curve(self.knots, self.curves[c]))
            )
            for c in range(3)
        )
        return ShaperMatrixProfile(
            name=name,
            primaries=(primaries[0], primaries[1], primaries[2]),
            white=(float(white[0] / white.sum()), float(white[1] / white.sum())),
            transfers=(transfers[0], transfers[1], transfers[2]),
            black_level=float(np.clip(self.black[1] / white[1], 0.0, 0.99)),
            description=description,
            source=source,
        )


def _table_curve(knots: np.ndarray, curve: np.ndarray, entries: int = 33) -> np.ndarray:
    """The curve resampled at equally spaced codes, strictly increasing
    from 0 to 1 as profile tables must be."""
    from scipy.interpolate import PchipInterpolator

    values = PchipInterpolator(knots, curve)(np.linspace(0.0, 1.0, entries))
    values = np.maximum.accumulate(values + np.arange(entries) * 1e-7)
    result: np.ndarray = (values - values[0]) / (values[-1] - values[0])
    return result


def fit_shaper_matrix(
    codes: np.ndarray, xyz: np.ndarray, knots: int = 11, evaluations: int = 200
) -> tuple[ShaperMatrix, np.ndarray]:
    """The model fitted to ``(n, 3)`` codes (0-255) and their measured XYZ
    (relative to the device white); returns it and its ΔE00 on those colours."""
    from scipy.optimize import least_squares

    from calibration.colour_science import colour as _colour

    colour = _colour()
    codes01 = np.asarray(codes, dtype=float) / 255.0
    white = xyz[np.argmax(codes.sum(axis=1))]
    white_xy = white[:2] / white.sum()
    reference = colour.XYZ_to_Lab(xyz, illuminant=white_xy)
    grid = np.linspace(0.0, 1.0, knots)

    def unpack(parameters: np.ndarray) -> ShaperMatrix:
        matrix = parameters[:9].reshape(3, 3)
        black = parameters[9:12]
        curves = []
        for channel in range(3):
            rises = np.exp(
                parameters[12 + (knots - 1) * channel : 12 + (knots - 1) * (channel + 1)]
            )
            values = np.concatenate([[0.0], np.cumsum(rises)])
            curves.append(values / values[-1])
        return ShaperMatrix(grid, np.array(curves), matrix, black)

    def errors(parameters: np.ndarray) -> np.ndarray:
        model = unpack(parameters)
        lab = colour.XYZ_to_Lab(np.maximum(model.xyz(codes01), 0.0), illuminant=white_xy)
        result: np.ndarray = colour.delta_E(lab, reference, method="CIE 2000")
        return result

    # Start: gamma 2.2 curves and the least-squares matrix for them.
    start_light = codes01**2.2
    black = xyz[np.argmin(codes.sum(axis=1))]
    matrix = np.linalg.lstsq(start_light, xyz - black, rcond=None)[0].T
    rises = np.log(np.diff(grid**2.2) + 1e-4)
    start = np.concatenate([matrix.ravel(), black, np.tile(rises, 3)])
    fitted = least_squares(errors, start, max_nfev=evaluations, x_scale="jac").x
    return unpack(fitted), errors(fitted)


def grey_balance(profile: DeviceProfile, steps: int = 17) -> np.ndarray:
    """Grey balance of the whole transform: the CIELAB chroma, relative to
    the device white, of neutral greys (L* 10 to 100) encoded for the
    profile and shown by it; 0 when greys come out grey."""
    from calibration.colour_science import colour as _colour
    from portray.display import device_codes_to_xyz, xyz_to_device_codes

    colour = _colour()
    white = profile.white_xyz
    lightness = np.linspace(10.0, 100.0, steps)
    greys = colour.Lab_to_XYZ(
        np.stack([lightness, np.zeros(steps), np.zeros(steps)], axis=1),
        illuminant=np.array(profile.white),
    )
    codes = xyz_to_device_codes(greys, profile, white)
    shown = device_codes_to_xyz(codes, profile, 8, scene_white=None)
    black = device_codes_to_xyz(np.zeros((1, 3), np.uint8), profile, 8, scene_white=None)[0]
    relative = (shown - black) / (1.0 - black[1])
    lab = colour.XYZ_to_Lab(relative, illuminant=np.array(profile.white))
    result: np.ndarray = np.hypot(lab[:, 1], lab[:, 2])
    return result
