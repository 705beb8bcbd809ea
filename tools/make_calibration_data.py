"""Writes calibration/data/*.csv from colour-science, which the runtime does
not import: a camera's spectral sensitivities (Nikon 5100, NPL
measurements), the ColorChecker's reflectances (N Ohta) and the light
box's illuminant (CIE D50), on 380-780 nm at 5 nm.

Usage: python tools/make_calibration_data.py
"""

from __future__ import annotations

from pathlib import Path

import colour
import numpy as np

FOLDER = Path(__file__).resolve().parent.parent / "calibration" / "data"
SHAPE = colour.SpectralShape(380, 780, 5)
WAVELENGTHS = np.arange(380, 781, 5)


def write(name: str, source: str, columns: dict[str, np.ndarray]) -> None:
    lines = [
        f"# {source}",
        "# 380-780 nm at 5 nm; tools/make_calibration_data.py",
        "wavelength_nm," + ",".join(columns),
    ]
    for index, wavelength in enumerate(WAVELENGTHS):
        lines.append(
            f"{wavelength}," + ",".join(f"{values[index]:.6g}" for values in columns.values())
        )
    (FOLDER / name).write_text("\n".join(lines) + "\n")
    print(f"wrote {FOLDER / name}")


def main() -> None:
    FOLDER.mkdir(parents=True, exist_ok=True)
    camera = colour.characterisation.MSDS_CAMERA_SENSITIVITIES["Nikon 5100 (NPL)"]
    camera = camera.copy().extrapolate(SHAPE).align(SHAPE)
    write(
        "nikon-5100-npl.csv",
        "Camera spectral sensitivities: colour-science "
        'MSDS_CAMERA_SENSITIVITIES["Nikon 5100 (NPL)"]',
        {name: camera.values[:, i] for i, name in enumerate(("red", "green", "blue"))},
    )
    checker = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    write(
        "colorchecker-ohta.csv",
        'ColorChecker reflectances: colour-science SDS_COLOURCHECKERS["ColorChecker N Ohta"]',
        {
            name.replace(" ", "_"): sd.copy().extrapolate(SHAPE).align(SHAPE).values
            for name, sd in checker.items()
        },
    )
    d50 = colour.SDS_ILLUMINANTS["D50"].copy().align(SHAPE)
    write(
        "d50.csv",
        'Light box illuminant: colour-science SDS_ILLUMINANTS["D50"]',
        {"power": d50.values},
    )


if __name__ == "__main__":
    main()
