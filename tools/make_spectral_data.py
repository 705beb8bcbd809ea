"""Writes portray/data/spectral-1nm.csv from colour-science.

The renderer must not import colour-science (about 1 s) on every run, so the
two tables it needs are shipped as data, at 1 nm from 380 to 780 nm:

- the CIE 1931 2-degree colour matching functions;
- Mallett and Yuksel's (2019) three basis spectra for linear sRGB/Rec.709,
  linearly interpolated from their 5 nm table and normalised so that they
  sum to exactly 1 at every wavelength (white reflects 1.0 everywhere).

tests/portray/test_spectral.py checks the shipped file against colour-science.

Usage: python tools/make_spectral_data.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def spectral_table() -> np.ndarray:
    import colour

    wavelengths = np.arange(380, 781, 1.0)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    # Clip round-off below zero (z̄ is about -2e-21 in the red).
    cmf_values = np.clip(np.array([cmfs[w] for w in wavelengths]), 0.0, None)
    basis = colour.recovery.MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019
    basis_values = np.stack(
        [np.interp(wavelengths, basis.wavelengths, basis.values[:, i]) for i in range(3)], axis=1
    )
    basis_values /= basis_values.sum(axis=1, keepdims=True)
    return np.column_stack([wavelengths, cmf_values, basis_values])


def main() -> None:
    table = spectral_table()
    path = Path(__file__).resolve().parents[1] / "portray" / "data" / "spectral-1nm.csv"
    header = "wavelength_nm,x_bar,y_bar,z_bar,basis_red,basis_green,basis_blue"
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.10g")
    print(f"wrote {path} ({len(table)} rows)")


if __name__ == "__main__":
    main()
