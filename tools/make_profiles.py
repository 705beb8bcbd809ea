"""Writes the display profiles shipped in portray/data/profiles.

Usage: python tools/make_profiles.py  (needs colour-science, for the
Comtal-class monitor's primary spectra; the shipped files are the output).
"""

from __future__ import annotations

import json
from pathlib import Path

import colour

FOLDER = Path(__file__).resolve().parent.parent / "portray" / "data" / "profiles"


def write(name: str, document: dict[str, object]) -> None:
    document = {"format": "portray-display-profile", "version": 1, "name": name, **document}
    path = FOLDER / f"{name}.json"
    path.write_text(json.dumps(document, indent=2) + "\n")
    print(f"wrote {path}")


def main() -> None:
    FOLDER.mkdir(parents=True, exist_ok=True)
    write(
        "srgb",
        {
            "description": "An sRGB display (IEC 61966-2-1): Rec. 709 primaries, D65 white.",
            "source": "IEC 61966-2-1:1999",
            "placeholder": False,
            "primaries": {"red": [0.64, 0.33], "green": [0.30, 0.60], "blue": [0.15, 0.06]},
            "white": [0.3127, 0.3290],
            "black_level": 0.0,
            "bits": 8,
            "transfer": {"kind": "srgb"},
        },
    )
    spectra = colour.characterisation.MSDS_DISPLAY_PRIMARIES["Typical CRT Brainard 1997"]
    write(
        "comtal-crt",
        {
            "description": (
                "A 1980s colour monitor of the kind the Comtal Vision One/20 drove: the "
                "phosphor spectra of a typical CRT, its white the sum of the three at full "
                "drive, a typical CRT gamma and black level (not measured on a Comtal)."
            ),
            "source": (
                "colour-science MSDS_DISPLAY_PRIMARIES['Typical CRT Brainard 1997'] "
                "(Brainard, 'Cone contrast and opponent modulation color spaces', 1996/97); "
                "gamma 2.5 and black level 0.005 are typical CRT figures (Poynton)"
            ),
            "placeholder": False,
            "primary_spectra": {
                "wavelengths_nm": [float(w) for w in spectra.wavelengths],
                "red": [float(v) for v in spectra.values[:, 0]],
                "green": [float(v) for v in spectra.values[:, 1]],
                "blue": [float(v) for v in spectra.values[:, 2]],
            },
            "black_level": 0.005,
            "bits": 8,
            "transfer": {"kind": "gamma", "gamma": 2.5},
        },
    )
    write(
        "film-recorder",
        {
            "description": (
                "The channel space of a CRT film recorder exposing through Kodak Wratten "
                "25, 58 and 47 filters: PLACEHOLDER values (the filters' chromaticities "
                "under illuminant C) until calibration measures a recorder."
            ),
            "source": (
                "MacAdam, JOSA 35 (1945) 670, via ../shared/data/wratten-25-58-47.csv; "
                "white CIE illuminant C; gamma 2.4 a typical recorder CRT"
            ),
            "placeholder": True,
            "primaries": {
                "red": [0.6805, 0.3193],
                "green": [0.2500, 0.6885],
                "blue": [0.1477, 0.0412],
            },
            "white": [0.3101, 0.3162],
            "black_level": 0.0,
            "bits": 8,
            "transfer": {"kind": "gamma", "gamma": 2.4},
        },
    )


if __name__ == "__main__":
    main()
