"""The default spectral sampling (the optimised 6-sample rule) against a
dense reference (400 equal 1 nm bands) on ColorChecker patches under a
white, an incandescent-like and a fluorescent-like light; and the report's
eight 50 nm bands, which it replaces as the default, for comparison."""

from __future__ import annotations

import colorsys
import warnings

import numpy as np
import pytest

import portray
from portray.rendering import RenderSettings
from portray.spectral import BandLayout, SampleLayout, SpectralBands


def _hsv(rgb: np.ndarray) -> str:
    h, s, v = colorsys.rgb_to_hsv(*(float(c) for c in rgb))
    return f"hsv({h:.6f}, {s:.6f}, {v:.6f})"


def _checker_and_lights() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    import colour

    checker = colour.CCS_COLOURCHECKERS["ColorChecker24 - After November 2014"]
    patches = colour.XYZ_to_RGB(
        colour.xyY_to_XYZ(np.array(list(checker.data.values()))),
        "sRGB",
        illuminant=checker.illuminant,
        chromatic_adaptation_transform="Bradford",
        apply_cctf_encoding=False,
    )
    lights = {"white": np.ones(3)}
    for name, illuminant in (("incandescent", "A"), ("fluorescent", "FL2")):
        with warnings.catch_warnings():
            # colour-science notes that it aligns its default illuminant E
            # to the matching functions' wavelengths: expected here.
            warnings.simplefilter("ignore", colour.utilities.ColourRuntimeWarning)
            light_xyz = colour.sd_to_XYZ(colour.SDS_ILLUMINANTS[illuminant]) / 100
        rgb = colour.XYZ_to_RGB(
            light_xyz,
            "sRGB",
            illuminant=np.array([1 / 3, 1 / 3]),
            chromatic_adaptation_transform=None,
            apply_cctf_encoding=False,
        )
        lights[name] = np.clip(rgb, 1e-4, None) / np.clip(rgb, 1e-4, None).max()
    return np.clip(patches, 0.0, 1.0), lights


def _patches(
    layout: BandLayout | SampleLayout, patches: np.ndarray, light: np.ndarray
) -> np.ndarray:
    """XYZ of each patch (a row of blocks seen square on) and of a white one."""
    text = "camera at (0, 0, 60)\nambient intensity 0 white\n"
    text += f"light beam intensity 1 {_hsv(light)} at (0, 0, 1) toward (0, 0, 0)\n"
    everything = [*patches, np.ones(3)]
    for index, rgb in enumerate(everything):
        x = (index - (len(everything) - 1) / 2) * 1.0
        text += f"object is dullest {_hsv(rgb)} block at ({x}, 0, 0) scale (0.45, 0.45, 0.1)\n"
    xyz = portray.render_text(
        text, RenderSettings(width=500, height=9, bands=layout, aa_threshold=None)
    ).xyz
    # Patch centres: the row spans 25 units; 500 pixels see 60 * 36 / 50 = 43.2.
    columns = [round(250 + (i - 12) * 500 / 43.2 - 0.5) for i in range(len(everything))]
    return xyz[4, columns].astype(float)


def _delta_e(truth: np.ndarray, estimate: np.ndarray) -> np.ndarray:
    import colour

    lab = [
        colour.XYZ_to_Lab(values[:-1] / values[-1][1], colour.XYZ_to_xy(values[-1]))
        for values in (truth, estimate)
    ]
    return np.asarray(colour.delta_E(lab[0], lab[1], method="CIE 2000"))


@pytest.mark.parametrize("light", ["white", "incandescent", "fluorescent"])
def test_the_default_sampling_matches_a_dense_reference(light: str) -> None:
    patches, lights = _checker_and_lights()
    truth = _patches(BandLayout.equal(400), patches, lights[light])
    default = _delta_e(truth, _patches(RenderSettings().bands, patches, lights[light]))
    report = _delta_e(truth, _patches(BandLayout.equal(8), patches, lights[light]))
    assert default.mean() <= 0.5 and default.max() < 1.0, (default.mean(), default.max())
    # The report's bands stay available, and are what the default improves on.
    assert report.mean() > 1.0 > 10 * default.mean()


def test_the_sample_rules_keep_white_exact() -> None:
    for count in (4, 6, 8):
        bands = SpectralBands(SampleLayout.optimised(count))
        white = bands.spectrum_of_rgb((1.0, 1.0, 1.0))
        assert np.allclose(white, 1.0, rtol=0, atol=1e-12)
        assert bands.white_xyz[1] == pytest.approx(1.0, abs=1e-12)
        assert (bands.xyz_weights >= 0).all()
    with pytest.raises(ValueError, match="4, 6, 8 samples"):
        SampleLayout.optimised(5)


def test_a_white_plane_under_a_unit_beam_has_y_one_with_samples() -> None:
    result = portray.render_text(
        "camera at (0, 10, 0.001)\nambient intensity 0 white\n"
        "light beam intensity 1 white at (0, 10, 0) toward (0, 0, 0)\n"
        "object is dullest white block at (0, 0, 0) scale (100, 0.01, 100)\n",
        RenderSettings(width=8, height=8, aa_threshold=None),
    )
    assert np.allclose(result.xyz[..., 1], 1.0, atol=1e-6)
