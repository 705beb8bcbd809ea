"""How far a spectral sample rule can be from the dense spectrum, for the
spectra of one scene: the render plan's proof that fewer samples are enough.

Every spectrum the renderer makes is one of the scene's colours (materials,
lights, ambient, background) recovered as a spectrum, and what a ray brings
to the eye is an emitter's spectrum (a light, the ambient light or the
background) times the spectra of the surfaces on its way: a diffuse colour,
a pure material's specular colour, a transparent body's filter, or white
(a composite highlight, a clear surface). So the colours a render can show,
per unit of light, are the products of one emitter and up to ``depth`` such
factors, and for each the rule's XYZ can be compared with the exact 1 nm
integral. A pixel is a sum of such products with non-negative weights
(distances, cosines, Fresnel factors, fog), so if no product's X, Y or Z is
off by more than ``bound`` times its emitter's luminance, no pixel's is off
by more than ``bound`` times what it would be with every surface white:
the error in the unit adaptive depth control uses (1/512 of white). Pure
materials' Fresnel colour, which drifts from the colour toward white at
grazing angles, is covered at its two ends.

Examples
--------
>>> from portray.spectral import SampleLayout
>>> bound = spectral_error_bound([(1.0, 1.0, 1.0)], [(0.5, 0.5, 0.5)], 1,
...                              SampleLayout.optimised(6))
>>> bound < 1e-3
True
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from portray.spectral import SampleLayout, SpectralBands, _table

Rgb = tuple[float, float, float]


def spectral_error_bound(
    emitters: Sequence[Rgb],
    surfaces: Sequence[Rgb],
    depth: int,
    layout: SampleLayout,
    stop_above: float = float("inf"),
) -> float:
    """The largest difference in X, Y or Z between ``layout`` and the 1 nm
    spectrum over every product of one emitter colour and up to ``depth``
    surface colours (white among them; none: the background seen
    directly), relative to the emitter's luminance. The search stops at
    the first product above ``stop_above`` and returns its error: enough to
    know that the rule fails a bound."""
    table = _table()
    basis = table[:, 4:7]
    # The trapezoid rule on the 1 nm table: the integral the rules are
    # fitted to (tools/make_spectral_samples.py).
    step = np.full(len(table), 1.0)
    step[[0, -1]] = 0.5
    cmf = table[:, 1:4] * step[:, None]
    bands = SpectralBands(layout)
    factors = sorted({*map(_rgb, surfaces), (1.0, 1.0, 1.0)})
    dense_factors = [np.clip(basis @ np.asarray(f), 0.0, None) for f in factors]
    rule_factors = [np.clip(bands.spectrum_of_rgb(f), 0.0, None) for f in factors]
    white_y = float(cmf[:, 1].sum())
    largest = 0.0
    for emitter in sorted(set(map(_rgb, emitters))):
        dense_emitter = np.clip(basis @ np.asarray(emitter), 0.0, None)
        rule_emitter = np.clip(bands.spectrum_of_rgb(emitter), 0.0, None)
        luminance = float(cmf[:, 1] @ dense_emitter) / white_y
        if luminance <= 0.0:
            continue
        for count in range(depth + 1):
            for chosen in itertools.combinations_with_replacement(range(len(factors)), count):
                dense = dense_emitter.copy()
                rule = rule_emitter.copy()
                for index in chosen:
                    dense *= dense_factors[index]
                    rule *= rule_factors[index]
                exact = cmf.T @ dense / white_y
                error = float(np.abs(bands.xyz_weights @ rule - exact).max()) / luminance
                largest = max(largest, error)
                if largest > stop_above:
                    return largest
    return largest


def _rgb(colour: Sequence[float]) -> Rgb:
    return (float(colour[0]), float(colour[1]), float(colour[2]))


FEWER_SAMPLES_BOUND = 1 / 512
"""The largest spectral error the plan accepts from a rule with fewer
samples than the default, relative to white as in ``spectral_error_bound``:
adaptive depth control's threshold."""
BOUND_DEPTH = 3
"""Surfaces a ray's light meets that the bound covers."""
MOST_FACTORS = 24
"""Distinct surface colours beyond which the bound is not worked out (the
products grow as the cube): the default rule is kept."""


def fewest_samples(
    colours: dict[str, Any], layout: SampleLayout, *, bound_kept: bool = False
) -> tuple[SampleLayout, float | None]:
    """The rule with the fewest samples, among ``layout`` and the shipped
    ones with fewer, whose error bound for this scene's colours
    (``compiled.colors()``) is at most ``FEWER_SAMPLES_BOUND``; and that bound
    (``None`` when there are too many colours to work it out, or when
    ``layout`` is kept and ``bound_kept`` is false: a render needs only the
    decision, ``portray plan`` prints the bound too)."""
    from portray.spectral import SAMPLE_COUNTS

    emitters = [_rgb(c) for c in (*colours["lights"], colours["ambient"], colours["background"])]
    surfaces = [_rgb(c) for c in colours["materials"]]
    if len(set(surfaces)) > MOST_FACTORS:
        return layout, None
    for count in sorted(c for c in SAMPLE_COUNTS if c < layout.count):
        fewer = SampleLayout.optimised(count)
        bound = spectral_error_bound(
            emitters, surfaces, BOUND_DEPTH, fewer, stop_above=FEWER_SAMPLES_BOUND
        )
        if bound <= FEWER_SAMPLES_BOUND:
            return fewer, bound
    if not bound_kept:
        return layout, None
    return layout, spectral_error_bound(emitters, surfaces, BOUND_DEPTH, layout)
