"""Spectral bands: the band layout, band-averaged CIE 1931 colour matching
functions, and spectra recovered from linear Rec.709 RGB.

Colours of the scene language are linear RGB (Rec.709 primaries). Each
becomes a spectrum by Mallett and Yuksel's (2019) method: a combination of
three basis spectra that sum to 1, so white is exactly 1.0 in every band and
every colour in [0, 1] stays within [0, 1]; a white light is equal-energy
(illuminant E). The tables come from colour-science and ship as
``portray/data/spectral-1nm.csv`` (``tools/make_spectral_data.py``), so
rendering never imports colour-science.

Examples
--------
>>> layout = BandLayout.equal(8)
>>> layout.edges[:3]
array([380., 430., 480.])
>>> bands = SpectralBands(layout)
>>> [round(float(v), 12) for v in bands.xyz_weights.sum(axis=1)][1]
1.0
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from importlib import resources

import numpy as np

LOWEST_NM = 380.0
HIGHEST_NM = 780.0


@cache
def _table() -> np.ndarray:
    """Columns: wavelength, x̄, ȳ, z̄, and the three basis spectra, at 1 nm."""
    text = resources.files("portray").joinpath("data/spectral-1nm.csv").read_text()
    table = np.loadtxt(text.splitlines(), delimiter=",", skiprows=1)
    # The CIE tables carry round-off below zero (z̄ near -2e-21 in the red).
    table[:, 1:7] = np.clip(table[:, 1:7], 0.0, None)
    table[:, 4:7] /= table[:, 4:7].sum(axis=1, keepdims=True)
    return table


@dataclass(frozen=True)
class BandLayout:
    """Contiguous spectral bands given by their edges in nanometres."""

    edges: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        edges = np.asarray(self.edges, dtype=float)
        if edges.ndim != 1 or len(edges) < 2:
            raise ValueError("a band layout needs at least two edges")
        if np.any(np.diff(edges) <= 0):
            raise ValueError("band edges must increase")
        if edges[0] < LOWEST_NM or edges[-1] > HIGHEST_NM:
            raise ValueError(f"band edges must lie within {LOWEST_NM:g}-{HIGHEST_NM:g} nm")
        object.__setattr__(self, "edges", edges)

    @classmethod
    def equal(
        cls, count: int, lowest: float = LOWEST_NM, highest: float = HIGHEST_NM
    ) -> BandLayout:
        """``count`` bands of equal width; 8 gives the report's 50 nm bands."""
        if count < 1:
            raise ValueError(f"the number of bands must be at least 1, not {count}")
        return cls(np.linspace(lowest, highest, count + 1))

    @property
    def count(self) -> int:
        return len(self.edges) - 1

    @property
    def centres(self) -> np.ndarray:
        centres: np.ndarray = (self.edges[:-1] + self.edges[1:]) / 2
        return centres

    def __eq__(self, other: object) -> bool:
        return isinstance(other, BandLayout) and np.array_equal(self.edges, other.edges)

    def __hash__(self) -> int:
        return hash(self.edges.tobytes())

    def describe(self) -> str:
        return f"{self.count} bands {self.edges[0]:g}-{self.edges[-1]:g} nm"


SAMPLE_COUNTS = (4, 6, 8)
DEFAULT_SAMPLES = 6


@cache
def _sample_layouts() -> dict[str, dict[str, list[float]]]:
    import json

    text = resources.files("portray").joinpath("data/spectral-samples.json").read_text()
    layouts: dict[str, dict[str, list[float]]] = json.loads(text)["layouts"]
    return layouts


@dataclass(frozen=True)
class SampleLayout:
    """Spectral sampling by quadrature: every spectrum is evaluated at
    ``wavelengths`` and XYZ is ``xyz_weights @ values``. The shipped rules
    (``tools/make_spectral_samples.py``) are fitted to the exact integrals
    of every product of up to three of the renderer's basis spectra, so a
    colour lit once comes out as a dense spectral reference gives it
    (docs/optics.md, "Spectral sampling")."""

    wavelengths: np.ndarray = field(repr=False)
    xyz_weights: np.ndarray = field(repr=False)

    @classmethod
    def optimised(cls, count: int = DEFAULT_SAMPLES) -> SampleLayout:
        """The shipped rule of ``count`` samples (4, 6 or 8)."""
        layouts = _sample_layouts()
        if str(count) not in layouts:
            raise ValueError(
                f"optimised spectral sampling has {', '.join(map(str, SAMPLE_COUNTS))} samples, "
                f"not {count}"
            )
        layout = layouts[str(count)]
        return cls(np.array(layout["wavelengths"]), np.array(layout["xyz_weights"]))

    @property
    def count(self) -> int:
        return len(self.wavelengths)

    def describe(self) -> str:
        return f"{self.count} optimised spectral samples"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, SampleLayout)
            and np.array_equal(self.wavelengths, other.wavelengths)
            and np.array_equal(self.xyz_weights, other.xyz_weights)
        )

    def __hash__(self) -> int:
        return hash(self.wavelengths.tobytes())


def _band_integrals(layout: BandLayout, columns: slice) -> np.ndarray:
    """∫ over each band of the piecewise-linear table columns: (bands, k)."""
    table = _table()
    wavelengths = table[:, 0]
    integrals = []
    for low, high in zip(layout.edges[:-1], layout.edges[1:], strict=True):
        inside = (wavelengths > low) & (wavelengths < high)
        grid = np.concatenate([[low], wavelengths[inside], [high]])
        values = np.stack(
            [np.interp(grid, wavelengths, table[:, c]) for c in range(columns.start, columns.stop)],
            axis=1,
        )
        integrals.append(np.trapezoid(values, grid, axis=0))
    return np.array(integrals)


class SpectralBands:
    """The numbers the renderer needs for one band layout.

    Attributes
    ----------
    xyz_weights
        ``(3, bands)``: XYZ of a band spectrum is ``xyz_weights @ spectrum``,
        scaled so that a flat spectrum of 1.0 has Y = 1.
    basis
        ``(3, bands)``: band averages of the red, green and blue basis spectra.
    """

    def __init__(self, layout: BandLayout | SampleLayout) -> None:
        self.layout = layout
        if isinstance(layout, SampleLayout):
            # Point samples of the basis spectra, and the rule's own weights
            # (they already give a flat spectrum of 1 the luminance 1).
            table = _table()
            self.basis = np.stack(
                [
                    np.interp(layout.wavelengths, table[:, 0], table[:, column])
                    for column in (4, 5, 6)
                ]
            )
            self.xyz_weights = np.asarray(layout.xyz_weights, dtype=float).copy()
            return
        cmf = _band_integrals(layout, slice(1, 4))
        self.xyz_weights = (cmf / cmf[:, 1].sum()).T.copy()
        widths = np.diff(layout.edges)[:, None]
        self.basis = (_band_integrals(layout, slice(4, 7)) / widths).T.copy()

    def spectrum_of_rgb(self, rgb: tuple[float, float, float]) -> np.ndarray:
        """The band values of a linear Rec.709 colour."""
        # Not `@`: a BLAS call wakes OpenBLAS's worker threads, which then
        # spin for a while and take cores from the render that follows.
        weights = np.asarray(rgb, dtype=float)[:, None]
        spectrum: np.ndarray = (weights * self.basis).sum(axis=0)
        return spectrum

    @property
    def white_xyz(self) -> np.ndarray:
        """XYZ of a flat spectrum of 1: the scene white (illuminant E)."""
        white: np.ndarray = self.xyz_weights.sum(axis=1)
        return white
