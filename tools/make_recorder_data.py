"""Writes recorder/data/kinoton-75p.csv, the projector lamp the simulated
slides are viewed with, from colour-science (which the runtime does not
import). The Wratten and Kodachrome tables are copies of
../shared/data/*.csv with their sources in their headers.

Usage: python tools/make_recorder_data.py
"""

from __future__ import annotations

from pathlib import Path

import colour
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "recorder" / "data" / "kinoton-75p.csv"


def main() -> None:
    lamp = colour.SDS_LIGHT_SOURCES["Kinoton 75P"]
    values = lamp.copy().align(colour.SpectralShape(380, 780, 5)).values
    lines = [
        "# Relative spectral power of the Kinoton 75P xenon cinema projector lamp, "
        "380-780 nm at 5 nm.",
        '# Source: colour-science SDS_LIGHT_SOURCES["Kinoton 75P"] (colour 0.4.7), '
        "aligned to 5 nm; tools/make_recorder_data.py.",
        "wavelength_nm,power",
    ]
    lines += [f"{w},{v:.6g}" for w, v in zip(np.arange(380, 781, 5), values, strict=True)]
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
