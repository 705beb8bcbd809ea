"""Makes portray/data/spectral-samples.json: for 4, 6 and 8 samples, the
sample wavelengths and the XYZ weights of a quadrature for the renderer's
spectra (docs/optics.md, "Spectral sampling").

Every spectrum the renderer meets is a combination of the three
Mallett-Yuksel basis spectra, and what reaches the eye along a path is a
product of such spectra (light x surface x filter ...). A K-sample rule
evaluates each spectrum at K wavelengths and sums the products with
non-negative weights per X, Y, Z; the weights are fitted (non-negative
least squares) to the exact integrals against the CIE 1931 functions of
every product of one, two and three basis spectra (one exactly, and
white exactly in X, Y and Z), and the wavelengths chosen (Nelder-Mead from several starts)
to minimise the worst mean CIEDE2000, over three lights (white,
incandescent-like CIE A, fluorescent-like CIE F2), of the 24 ColorChecker
colours lit once.

Usage: python tools/make_spectral_samples.py  (about a minute)
"""

from __future__ import annotations

import itertools
import json
import warnings
from pathlib import Path

import numpy as np

OUTPUT = Path(__file__).parents[1] / "portray/data/spectral-samples.json"
COUNTS = (4, 6, 8)


def colorchecker_and_lights() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The 24 ColorChecker colours in linear Rec. 709 (clipped to [0, 1]),
    and the three lights' colours, each scaled to a largest channel of 1:
    white, incandescent (CIE A) and fluorescent (CIE F2). The rules are
    fitted on these; bench/spectral_study.py judges them on them."""
    import colour

    checker = colour.CCS_COLOURCHECKERS["ColorChecker24 - After November 2014"]
    xyz = colour.xyY_to_XYZ(np.array(list(checker.data.values())))
    colours = colour.XYZ_to_RGB(
        xyz,
        "sRGB",
        illuminant=checker.illuminant,
        chromatic_adaptation_transform="Bradford",
        apply_cctf_encoding=False,
    )

    def light(illuminant: str) -> np.ndarray:
        rgb = colour.XYZ_to_RGB(
            colour.sd_to_XYZ(colour.SDS_ILLUMINANTS[illuminant]) / 100,
            "sRGB",
            illuminant=np.array([1 / 3, 1 / 3]),
            chromatic_adaptation_transform=None,
            apply_cctf_encoding=False,
        )
        rgb = np.clip(rgb, 1e-4, None)
        return np.asarray(rgb / rgb.max())

    lights = {"white": np.ones(3), "incandescent": light("A"), "fluorescent": light("FL2")}
    return np.clip(colours, 0.0, 1.0), lights


def main() -> None:
    import colour
    from scipy.optimize import minimize, nnls

    from portray.spectral import _table

    warnings.filterwarnings("ignore", module="colour")
    table = _table()
    wavelengths, cmf, basis = table[:, 0], table[:, 1:4], table[:, 4:7]
    products = []
    for degree in (1, 2, 3):
        for combination in itertools.combinations_with_replacement(range(3), degree):
            product = np.prod(basis[:, list(combination)], axis=1)
            exact = np.trapezoid(cmf * product[:, None], wavelengths, axis=0)
            products.append((degree, combination, exact))

    def weights_for(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # Six samples or more integrate every single basis spectrum exactly
        # (to 1e-12: any colour under a white light, the background); four
        # cannot with non-negative weights, and are fitted more loosely.
        single = 1e6 if len(samples) >= 6 else 100.0
        at = np.stack([np.interp(samples, wavelengths, basis[:, i]) for i in range(3)], axis=1)
        rows = np.array([np.prod(at[:, list(c)], axis=1) for _, c, _ in products])
        targets = np.array([exact for _, _, exact in products])
        emphasis = np.array(
            [single if d == 1 else (1.0 if d == 2 else 0.3) for d, _, _ in products]
        )
        weights = np.stack(
            [nnls(rows * emphasis[:, None], targets[:, c] * emphasis)[0] for c in range(3)]
        )
        # White (a flat spectrum) exact in X, Y and Z, not only in Y: then a
        # grey scene is exact with any rule, and the error bound of the
        # render plan (portray.spectral_bound) starts from zero.
        white = np.trapezoid(cmf, wavelengths, axis=0)
        return at, weights * (white / white[1] / (weights @ np.ones(len(samples))))[:, None]

    colours, lights = colorchecker_and_lights()

    def exact_xyz(material: np.ndarray, lamp: np.ndarray) -> np.ndarray:
        spectrum = (basis @ material) * (basis @ lamp)
        return np.trapezoid(cmf * spectrum[:, None], wavelengths, axis=0)

    def errors(samples: np.ndarray) -> dict[str, np.ndarray]:
        at, weights = weights_for(np.sort(samples))
        found = {}
        for name, lamp in lights.items():
            truth = np.array([exact_xyz(c, lamp) for c in colours])
            white = exact_xyz(np.ones(3), lamp)
            lit = at @ lamp
            estimate = np.array([weights @ ((at @ c) * lit) for c in colours])
            estimate_white = weights @ lit
            found[name] = colour.delta_E(
                colour.XYZ_to_Lab(truth / white[1], colour.XYZ_to_xy(white)),
                colour.XYZ_to_Lab(estimate / estimate_white[1], colour.XYZ_to_xy(estimate_white)),
                method="CIE 2000",
            )
        return found

    def worst_mean(samples: np.ndarray) -> float:
        if (samples < 380).any() or (samples > 780).any():
            return 1e9
        return max(float(v.mean()) for v in errors(samples).values())

    document: dict[str, object] = {
        "format": "portray-spectral-samples",
        "version": 1,
        "source": "tools/make_spectral_samples.py",
        "layouts": {},
    }
    random = np.random.default_rng(0)
    for count in COUNTS:
        best = None
        for trial in range(6):
            start = (
                np.linspace(420, 680, count)
                if trial == 0
                else np.sort(random.uniform(400, 700, count))
            )
            result = minimize(
                worst_mean,
                start,
                method="Nelder-Mead",
                options={"maxiter": 1500, "xatol": 0.05, "fatol": 1e-6},
            )
            if best is None or result.fun < best.fun:
                best = result
        assert best is not None
        samples = np.sort(np.round(best.x, 2))
        _, weights = weights_for(samples)
        found = errors(samples)
        document["layouts"][str(count)] = {  # type: ignore[index]
            "wavelengths": [float(v) for v in samples],
            "xyz_weights": [[float(v) for v in row] for row in weights],
            "colorchecker_delta_e00_mean": {n: round(float(v.mean()), 4) for n, v in found.items()},
        }
        print(count, samples, {n: round(float(v.mean()), 3) for n, v in found.items()})
    OUTPUT.write_text(json.dumps(document, indent=1) + "\n")
    print(f"wrote {OUTPUT}")


if __name__ == "__main__":
    main()
