"""Writes the display profiles shipped in portray/data/profiles.

The film-recorder profiles come from the simulated recorder's model: the
slide film's, and the motion-picture negative's with its print.

Usage: python tools/make_profiles.py  (needs colour-science, for the
Comtal-class monitor's primary spectra; the shipped files are the output).
"""

from __future__ import annotations

import json
from pathlib import Path

import colour

from devices.framebuffer import CHANNELS
from portray.display.profile import FORMAT, FORMAT_VERSION

TABLE_SIZE = 17  # grid points a side of the motion-picture film's table
FOLDER = Path(__file__).resolve().parent.parent / "portray" / "data" / "profiles"


def write(name: str, document: dict[str, object]) -> None:
    document = {"format": FORMAT, "version": FORMAT_VERSION, "name": name, **document}
    path = FOLDER / f"{name}.json"
    text = json.dumps(document, indent=2) + "\n"
    table = document.get("table")
    if isinstance(table, dict):
        # A table's numbers one grid row (its blue axis) a line, not one a line.
        row = 3 * int(table["size"])
        numbers = table["xyz"]
        rows = ",\n      ".join(
            ", ".join(json.dumps(value) for value in numbers[start : start + row])
            for start in range(0, len(numbers), row)
        )
        spread = json.dumps(numbers, indent=2).replace("\n", "\n    ")
        text = text.replace(f'"xyz": {spread}', f'"xyz": [\n      {rows}\n    ]')
    path.write_text(text)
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
    write("film-recorder", film_recorder())
    write("film-recorder-vision3", film_recorder_negative())


def film_recorder() -> dict[str, object]:
    """The simulated recorder's channel space from its model (CRT, Wratten
    filters, Kodachrome 25, Kinoton 75P lamp) at the film's default
    exposures: a placeholder until calibration measures a recorder."""
    import numpy as np

    from recorder.sim import physics
    from recorder.sim.physics import flat_patch_densities as densities
    from recorder.sim.roll import projected_slide

    def xy(codes: list[int]) -> list[float]:
        xyz, _ = projected_slide(densities(np.array([[codes]])))
        value = xyz[0, 0]
        return [round(float(value[0] / value.sum()), 5), round(float(value[1] / value.sum()), 5)]

    tables = {}
    steps = np.arange(33) * 255 / 32
    for channel, name in enumerate(CHANNELS):
        codes = np.full((33, 3), 255.0)
        codes[:, channel] = steps
        layer_density = densities(codes)[channel]
        transmittance = np.power(10.0, -(layer_density - layer_density[-1]))
        relative = (transmittance - transmittance[0]) / (transmittance[-1] - transmittance[0])
        # The toe is flat (every low code gives Dmax); a tiny ramp keeps the
        # table invertible there.
        relative = np.maximum.accumulate(relative + np.arange(33) * 1e-6)
        relative = (relative - relative[0]) / (relative[-1] - relative[0])
        tables[name] = {"kind": "table", "table": [round(float(v), 7) for v in relative]}
    _, curves = physics.characteristic_curves()
    black = float(10 ** -(curves[1, 0] - curves[1, -1]))
    return {
        "description": (
            "The channel space of the simulated Matrix 3000 with Kodachrome 25 at its default "
            "exposures, projected with a Kinoton 75P lamp: primaries and white of the projected "
            "slide, per-channel tables from code value to relative transmittance. PLACEHOLDER "
            "computed from the simulator's model until calibration measures a recorder."
        ),
        "source": "tools/make_profiles.py from recorder.sim.physics (docs/film-simulation.md)",
        "placeholder": True,
        "primaries": {"red": xy([255, 0, 0]), "green": xy([0, 255, 0]), "blue": xy([0, 0, 255])},
        "white": xy([255, 255, 255]),
        "black_level": round(black, 6),
        "bits": 8,
        "transfer": tables,
    }


def film_recorder_negative() -> dict[str, object]:
    """The simulated recorder's channel space on VISION3 50D printed on 2383
    (the animation camera backs' film) at the film's default exposures.

    A negative printed to a positive is far from a sum of three primaries
    (each print layer sees all three negative dyes, and the print's curves
    bend them), so the profile is a 3-D table: the projected print's XYZ
    over a 17^3 grid of codes, inverted by search. Its shaper-and-matrix
    approximation, the search's first guess, is the print's response near
    the grey axis: each primary the change of the projected XYZ for a small
    step of its channel about mid greys, the white the print's at full
    drive, and each channel's table its share, through that matrix, of the
    projected grey of equal codes. tests/recorder/test_cine_profile.py
    measures the result through recorder.sim.lab.
    """
    import numpy as np

    from portray.display.colorimetry import rgb_to_xyz_matrix
    from recorder.sim.lab import flat_patch_xyz

    def chromaticity(xyz: np.ndarray) -> tuple[float, float]:
        return round(float(xyz[0] / xyz.sum()), 5), round(float(xyz[1] / xyz.sum()), 5)

    full = flat_patch_xyz(np.array([[255.0, 255.0, 255.0]]), "V16")[0]

    def shown(codes: np.ndarray) -> np.ndarray:
        result: np.ndarray = flat_patch_xyz(codes, "V16") / full[1]
        return result

    black = shown(np.zeros((1, 3)))[0]
    # The response to a step of 8 codes in each channel about four greys.
    steps_about = np.zeros((3, 3))
    for grey in (96.0, 128.0, 160.0, 192.0):
        about = shown(np.full((1, 3), grey))[0]
        stepped = shown(np.full((3, 3), grey) + 8.0 * np.eye(3))
        steps_about += stepped - about
    primaries = [chromaticity(steps_about[channel]) for channel in range(3)]
    white_xy = chromaticity(full)
    matrix = rgb_to_xyz_matrix(primaries, white_xy)
    steps = np.arange(33) * 255 / 32
    greys = shown(np.repeat(steps[:, None], 3, axis=1))
    shares = np.linalg.solve(matrix, ((greys - black) / (1.0 - black[1])).T).T
    tables = {}
    for channel, name in enumerate(CHANNELS):
        # The print's toe gives near-equal light for the lowest codes; a
        # tiny ramp keeps the table invertible there.
        relative = np.maximum.accumulate(shares[:, channel] + np.arange(33) * 1e-6)
        relative = (relative - relative[0]) / (relative[-1] - relative[0])
        tables[name] = {"kind": "table", "table": [round(float(v), 7) for v in relative]}
    # The table the profile inverts: the print's XYZ over a 17^3 grid of codes.
    grid = np.linspace(0.0, 255.0, TABLE_SIZE)
    codes = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), -1).reshape(-1, 3)
    table = [round(float(value), 7) for value in shown(codes).ravel()]
    return {
        "description": (
            "The channel space of the simulated Matrix 3000 with an animation camera back on "
            "Kodak VISION3 50D, printed on 2383 and projected with a Kinoton 75P lamp, at the "
            "film's default exposures: primaries the print's response about its grey axis, "
            "white the print's at full drive, tables fitted to its grey axis; a 17^3 table "
            "of the print's XYZ, which the profile inverts. PLACEHOLDER "
            "computed from the simulator's model until calibration measures a recorder."
        ),
        "source": "tools/make_profiles.py from recorder.sim.lab (docs/film-simulation.md)",
        "placeholder": True,
        "primaries": {name: list(primaries[channel]) for channel, name in enumerate(CHANNELS)},
        "white": list(white_xy),
        "black_level": round(float(black[1]), 6),
        "bits": 8,
        "transfer": tables,
        "table": {"size": TABLE_SIZE, "xyz": table},
    }


if __name__ == "__main__":
    main()
