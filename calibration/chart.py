"""Finding a ColorChecker Classic in a photograph, and believing it only
once it is verified (docs/calibration.md).

Proposals come from OpenCV's ``cv2.mcc``, given the photograph in colour
(it takes a chart's orientation from the patches' colours; on a grey copy
a chart can come out one patch off or turned), and, when none of mcc's
is believed, from lattices of patch-like squares
(:mod:`calibration.lattice`). A proposal is only a grid: a homography
from the chart's own grid (one unit per patch pitch) to the photograph,
refined on the patches' own centroids. On it the chart is laid every way
it could lie: as proposed, turned 180 degrees, mirrored either way, each
also shifted by a patch in any direction. A placement is believed only
when

* every patch lies inside the photograph, none is clipped, and every
  sampled square is uniform (one straddling an edge, glare, blur are not),
* the 24 colours are the chart's under one 3 x 3 camera matrix (a
  least-squares fit from the measured camera RGB to the chart's published
  XYZ leaves small CIEDE2000 residuals; a shifted or turned placement
  leaves large ones),
* the grey row (patches 19-24) falls from white to black,
* no other placement on its proposal is believed too, and, its grid
  settled on the chart's own labels, it is judged so again and its blur,
  measured on the patches' edges, mixes little of the neighbours into
  the squares read.

Otherwise the photograph is refused, with the reason and, on request, a
picture of the squares tried.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from calibration.geometry import MeasurementError

ROWS, COLUMNS = 4, 6
PATCHES = ROWS * COLUMNS
# The sampled square's half side, in patch pitches: well inside a real
# chart's patch (0.7-0.9 pitch wide) with room for a registration a
# tenth of a pitch off.
HALF_SIDE = 0.2
# The placements tried: the chart's four symmetries of its 4 x 6 grid...
SYMMETRIES = ("as found", "turned 180 degrees", "mirrored left-right", "mirrored top-bottom")
# ... each shifted by up to a patch.
SHIFTS = tuple((dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1))
# The grid cells sampled around a proposal: one beyond the chart all round.
GRID_ROWS, GRID_COLUMNS = ROWS + 2, COLUMNS + 2
# A 3 x 3 fit of a real camera (not colorimetric, JPEG, a phone's tone
# curve, uneven light) to the chart leaves CIEDE2000 residuals of mean
# at most 7, max at most 26; a placement one patch off, turned or mirrored
# leaves mean 23 or more, max 35 or more (1,000 seeded cameras, bench/
# chart_registration.py). The limits sit between.
FIT_MEAN_LIMIT = 11.0
FIT_MAX_LIMIT = 30.0
# The grey row must fall by at least this ratio from patch to patch.
GREY_STEP = 0.97
# A square's outer band may differ from its core by this share of its
# level (the neighbours' colours creeping in under blur are more) ...
UNEVENNESS_LIMIT = 0.02
# ... over and above this many times the noise of that difference, and
# this many code steps of an 8-bit file.
NOISE_FACTOR = 4.0
CODE_STEPS = 2
# Blur that mixes more than this share of a patch's neighbours into the
# edges of its sampled square refuses the chart.
BLEEDING_LIMIT = 0.01
# A patch with more than this share of samples at the white level is clipped.
CLIPPED_SHARE = 0.02
CLIP_LEVEL = 0.995


class ChartError(MeasurementError):
    """A photograph whose ColorChecker is not found (``found_nothing``:
    the detector proposed no chart at all) or not believed."""

    def __init__(self, message: str, found_nothing: bool = False) -> None:
        super().__init__(message)
        self.found_nothing = found_nothing


@dataclass(frozen=True)
class Cells:
    """The grid cells around a proposal, sampled: per cell its robust
    mean and spread (per channel, linear), its unevenness (of its
    brightness), whether it lies wholly inside the photograph, and its
    share of clipped samples."""

    homography: np.ndarray  # chart grid (column, row) -> photograph pixels
    means: np.ndarray  # (GRID_ROWS, GRID_COLUMNS, 3)
    spreads: np.ndarray
    unevenness: np.ndarray  # (GRID_ROWS, GRID_COLUMNS)
    uneven: np.ndarray  # (GRID_ROWS, GRID_COLUMNS) bool: more than noise allows
    inside: np.ndarray  # (GRID_ROWS, GRID_COLUMNS) bool
    clipped: np.ndarray  # (GRID_ROWS, GRID_COLUMNS)


@dataclass(frozen=True)
class Placement:
    """The chart laid on a proposal's grid: which cell holds each patch."""

    symmetry: str
    shift: tuple[int, int]
    rows: np.ndarray  # (24,) grid rows (0 = the row before the chart's)
    columns: np.ndarray

    def describe(self) -> str:
        dr, dc = self.shift
        moved = [
            f"{abs(n)} {what}{'s' if abs(n) > 1 else ''} {way}"
            for n, what, way in (
                (dr, "row", "down" if dr > 0 else "up"),
                (dc, "column", "right" if dc > 0 else "left"),
            )
            if n
        ]
        return self.symmetry + (", shifted " + " and ".join(moved) if moved else "")


@dataclass(frozen=True)
class Verdict:
    """What the checks say of one placement."""

    placement: Placement
    inside: bool
    uneven: tuple[int, ...]  # patch numbers (1-24) not uniform
    fit_mean: float
    fit_max: float
    grey_in_order: bool
    clipped: tuple[int, ...] = ()  # patch numbers at the white level
    # Blur measured on the chart's edges (settled placements only): its
    # sigma in pitches, and the share of the neighbours it mixes into the
    # edges of the sampled squares.
    blur: float = 0.0
    bleeding: float = 0.0
    # Whether refining its grid on the chart's own patches converged.
    located: bool = True

    @property
    def believed(self) -> bool:
        return (
            self.inside
            and self.located
            and self.bleeding <= BLEEDING_LIMIT
            and not self.clipped
            and not self.uneven
            and self.grey_in_order
            and self.fit_mean <= FIT_MEAN_LIMIT
            and self.fit_max <= FIT_MAX_LIMIT
        )

    def failure(self) -> str:
        if not self.inside:
            return "part of the chart lies outside the photograph; photograph all of it"
        if not self.located:
            return (
                "its patches cannot be located to a twentieth of a pitch (out of focus, or "
                "the chart bent?); photograph it again, sharp and flat"
            )
        if self.bleeding > BLEEDING_LIMIT and not np.isfinite(self.blur):
            return (
                "its patches' edges cannot be told from the gaps between them (out of focus?); "
                "photograph it sharp"
            )
        if self.bleeding > BLEEDING_LIMIT:
            return (
                f"it is out of focus: the patches' edges are blurred over {self.blur:.0%} of a "
                f"patch pitch (sigma), which mixes about {self.bleeding:.0%} of their neighbours "
                "into the squares read; photograph it sharp"
            )
        if self.clipped:
            return (
                f"ColorChecker patch(es) {_listed(self.clipped)} are clipped at the white level: "
                "overexposed; photograph it with less exposure"
            )
        if self.uneven:
            return (
                f"patch(es) {_listed(self.uneven)} are not uniform (blurred, in glare, or "
                "covered); photograph it again, sharp and evenly lit"
            )
        if self.fit_mean > FIT_MEAN_LIMIT or self.fit_max > FIT_MAX_LIMIT:
            return (
                f"its 24 colours are not the ColorChecker's under one camera matrix (ΔE00 mean "
                f"{self.fit_mean:.1f}, max {self.fit_max:.1f}): not a ColorChecker Classic, "
                "not all of it, or misread"
            )
        return "its grey row (patches 19-24) does not fall from white to black"


def _listed(numbers: tuple[int, ...]) -> str:
    return ", ".join(map(str, numbers[:6])) + (" ..." if len(numbers) > 6 else "")


def patch_names() -> list[str]:
    """The 24 patches' names, 1 dark skin ... 24 black."""
    from calibration import spectra

    names = spectra.colorchecker()[0]
    return [name.split("_(")[0].replace("_", " ") for name in names]


def placements() -> list[Placement]:
    """Every placement tried, the one as proposed first."""
    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    moved = {
        "as found": (rows, columns),
        "turned 180 degrees": (ROWS - 1 - rows, COLUMNS - 1 - columns),
        "mirrored left-right": (rows, COLUMNS - 1 - columns),
        "mirrored top-bottom": (ROWS - 1 - rows, columns),
    }
    result = []
    for shift in sorted(SHIFTS, key=lambda s: abs(s[0]) + abs(s[1])):
        for symmetry in SYMMETRIES:
            r, c = moved[symmetry]
            result.append(Placement(symmetry, shift, r + 1 + shift[0], c + 1 + shift[1]))
    return result


def reference_xyz() -> np.ndarray:
    """The chart's XYZ on the light box (Y = 1 for a perfect white)."""
    from calibration import spectra

    _, reflectances = spectra.colorchecker()
    return spectra.xyz_under_light_box(reflectances)


def fit_errors(measured: np.ndarray) -> np.ndarray:
    """CIEDE2000 residuals ``(..., 24)`` of the best 3 x 3 matrix from
    measured camera RGB ``(..., 24, 3)`` to the chart's XYZ: least
    squares on each colour's error relative to its own size, so that the
    dark patches count as much as the light ones."""
    from calibration import spectra
    from calibration.colour_science import colour as _colour

    colour = _colour()
    reference = reference_xyz()
    measured = np.asarray(measured, dtype=float)
    weights = 1.0 / np.linalg.norm(reference, axis=1, keepdims=True)
    white = spectra.light_box_white()
    white_xy = white[:2] / white.sum()
    fitted = np.empty(measured.shape)
    for index in np.ndindex(measured.shape[:-2]):
        matrix = np.linalg.lstsq(measured[index] * weights, reference * weights, rcond=None)[0]
        fitted[index] = measured[index] @ matrix
    result: np.ndarray = colour.delta_E(
        colour.XYZ_to_Lab(np.maximum(fitted, 0.0), illuminant=white_xy),
        colour.XYZ_to_Lab(np.broadcast_to(reference, fitted.shape), illuminant=white_xy),
        method="CIE 2000",
    )
    return result


def grey_in_order(measured: np.ndarray) -> bool:
    """Whether patches 19-24 fall in brightness, each step clearly."""
    levels = np.asarray(measured, dtype=float)[18:24].sum(axis=1)
    return bool((levels[1:] < GREY_STEP * levels[:-1]).all())


def judge(cells: Cells, placement: Placement, fit: np.ndarray) -> Verdict:
    """The checks on one placement, its fit residuals ``fit`` (24,) given."""
    r, c = placement.rows, placement.columns
    inside = bool(
        (r >= 0).all() and (r < GRID_ROWS).all() and (c >= 0).all() and (c < GRID_COLUMNS).all()
    )
    if not inside or not cells.inside[r, c].all():
        return Verdict(placement, False, (), np.inf, np.inf, False)
    uneven = tuple(int(k) + 1 for k in np.flatnonzero(cells.uneven[r, c]))
    clipped = tuple(int(k) + 1 for k in np.flatnonzero(cells.clipped[r, c] > CLIPPED_SHARE))
    return Verdict(
        placement,
        True,
        uneven,
        float(fit.mean()),
        float(fit.max()),
        grey_in_order(cells.means[r, c]),
        clipped,
    )


def _pixels_per_pitch(homography: np.ndarray) -> int:
    """The rectified pictures' scale: the chart's pitch in the photograph,
    but at least 20 pixels (a small chart's squares need samples) and at
    most 60 (a large one's need no more)."""
    return int(np.clip(round(_pixels_per_pitch_raw(homography)), 20, 60))


def _apply(homography: np.ndarray, points: np.ndarray) -> np.ndarray:
    mapped = np.hstack([points, np.ones((len(points), 1))]) @ homography.T
    result: np.ndarray = mapped[:, :2] / mapped[:, 2:]
    return result


def _rectify(
    photo: np.ndarray, homography: np.ndarray, scale: int
) -> tuple[np.ndarray, np.ndarray]:
    """The photograph resampled onto the grid around the chart,
    ``scale`` pixels per pitch, with where it lay inside the photograph."""
    import cv2

    # Rectified pixel (u, v) lies at grid point ((u + 0.5) / scale - 1.5, ...).
    to_grid = np.array(
        [[1 / scale, 0, 0.5 / scale - 1.5], [0, 1 / scale, 0.5 / scale - 1.5], [0, 0, 1.0]]
    )
    to_photo = homography @ to_grid
    size = (GRID_COLUMNS * scale, GRID_ROWS * scale)
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    rectified = cv2.warpPerspective(photo, to_photo, size, flags=flags)
    coverage = cv2.warpPerspective(
        np.ones(photo.shape[:2], np.float32), to_photo, size, flags=flags
    )
    return rectified, coverage >= 0.999


def sample_cells(photo: np.ndarray, homography: np.ndarray, encoding: str = "linear") -> Cells:
    """Every grid cell's sampled square read from ``photo`` (linear;
    ``encoding`` says whether its values were 8-bit sRGB codes, whose
    steps are not unevenness)."""
    scale = _pixels_per_pitch(homography)
    rectified, coverage = _rectify(np.asarray(photo, dtype=np.float32), homography, scale)
    half = max(2, round(HALF_SIDE * scale))
    shape = (GRID_ROWS, GRID_COLUMNS)
    means, spreads = np.zeros((*shape, 3)), np.zeros((*shape, 3))
    unevenness, inside, clipped = np.zeros(shape), np.zeros(shape, bool), np.zeros(shape)
    for row, column in np.ndindex(shape):
        y, x = round((row + 0.5) * scale), round((column + 0.5) * scale)
        block = rectified[y - half : y + half, x - half : x + half]
        # A patch cut by the frame's edge is not a patch to read.
        reach = round(0.45 * scale)
        inside[row, column] = bool(coverage[y - reach : y + reach, x - reach : x + reach].all())
        samples = block.reshape(-1, 3)
        median = np.median(samples, axis=0)
        spread = 1.4826 * np.median(np.abs(samples - median), axis=0)
        keep = np.all(np.abs(samples - median) <= 3 * np.maximum(spread, 1e-6), axis=1)
        means[row, column] = samples[keep].mean(axis=0) if keep.any() else median
        spreads[row, column] = spread
        unevenness[row, column] = _edge_creep(block, scale)
        clipped[row, column] = float((samples >= CLIP_LEVEL).any(axis=1).mean())
    allowed = _creep_allowed(means, spreads, inside, homography, encoding)
    uneven: np.ndarray = np.asarray(unevenness > allowed)
    return Cells(homography, means, spreads, unevenness, uneven, inside, clipped)


def _creep_allowed(
    means: np.ndarray,
    spreads: np.ndarray,
    inside: np.ndarray,
    homography: np.ndarray,
    encoding: str,
) -> np.ndarray:
    """The edge creep a sharp patch may show in its brightness: a share of
    its level, the noise of a difference of two medians over the
    photograph pixels the core and the band cover (the photograph's noise
    being the typical spread of the cells), and two code steps of an
    8-bit file."""
    from calibration.photos import code_step

    noise = float(np.median(spreads[inside].mean(axis=1))) if inside.any() else 0.0
    pitch = _pixels_per_pitch_raw(homography)
    core_pixels = max(1.0, (0.2 * pitch) ** 2)
    band_pixels = max(1.0, (2 * HALF_SIDE * pitch) ** 2 - (0.28 * pitch) ** 2)
    difference = 1.25 * noise * np.sqrt(1 / core_pixels + 1 / band_pixels)
    level = np.maximum(means.mean(axis=2), 0.0)
    result: np.ndarray = (
        UNEVENNESS_LIMIT * level
        + NOISE_FACTOR * difference
        + CODE_STEPS * code_step(level, encoding)
    )
    return result


def _edge_creep(block: np.ndarray, scale: int) -> float:
    """How far the brightness of a sampled square's outer band differs
    from its core's: blur brings the neighbours in from the patch's
    edges, more at the band than at the core; noise, a lighting gradient
    or vignetting (symmetric about the middle) do not. Brightness, not
    each channel: JPEG keeps it at full resolution, but colour at half, in
    blocks that wander by several code steps near a saturated edge."""
    side = block.shape[0]
    middle = side / 2
    core = max(1, round(0.1 * scale))
    inner = max(core + 1, round(0.14 * scale))
    ys, xs = np.mgrid[0:side, 0:side]
    distance = np.maximum(np.abs(ys + 0.5 - middle), np.abs(xs + 0.5 - middle))
    brightness = block.mean(axis=2)
    centre = np.median(brightness[distance <= core])
    band = np.median(brightness[distance > inner])
    return float(abs(band - centre))


def grid_homography(quads: np.ndarray) -> np.ndarray | None:
    """The homography from the chart's grid to the photograph that the 24
    proposed patch quads (in chart order) make, or ``None`` when they do
    not lie on a 4 x 6 grid."""
    import cv2

    centres = np.asarray(quads, dtype=np.float64).reshape(PATCHES, 4, 2).mean(axis=1)
    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    grid = np.stack([columns, rows], axis=1).astype(np.float64)
    homography, _ = cv2.findHomography(grid, centres, 0)
    if homography is None:
        return None
    error = np.linalg.norm(_apply(homography, grid) - centres, axis=1).max()
    pitch = _pixels_per_pitch_raw(homography)
    if not np.isfinite(error) or pitch <= 0 or error > 0.2 * pitch:
        return None
    result: np.ndarray = homography
    return result


def refine_grid(photo: np.ndarray, homography: np.ndarray, rounds: int = 2) -> np.ndarray | None:
    """The proposal's grid fitted to the patches themselves: ``cv2.mcc``
    places its grid to a fraction of a pitch, which on a small chart
    would put the sampled squares across patch edges. Each patch is found
    as the centroid of the region around its proposed centre that has
    its colour (bounded by the chart's dark gaps), and the homography is
    fitted again to those centroids; a patch whose region runs into the
    chart's body (one as dark as the body) or beyond a pitch tells
    nothing and is left out, as are centroids far off the fit. ``None``
    when too few patches are found to lie on a grid."""
    photo = np.asarray(photo, dtype=np.float32)
    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    grid = np.stack([columns, rows], axis=1).astype(np.float64)
    for _ in range(rounds):
        scale = _pixels_per_pitch(homography)
        rectified, coverage = _rectify(photo, homography, scale)
        found: list[int] = []
        centroids: list[tuple[float, float]] = []
        for k in range(PATCHES):
            centre = ((columns[k] + 1.5) * scale, (rows[k] + 1.5) * scale)
            middle = _patch_centroid(rectified, coverage, centre, scale)
            if middle is not None:
                found.append(k)
                centroids.append(((middle[0] + 0.5) / scale - 1.5, (middle[1] + 0.5) / scale - 1.5))
        if len(found) < 12:
            return None
        located = _apply(homography, np.array(centroids))
        refined = _robust_homography(grid[found], located, _pixels_per_pitch_raw(homography))
        if refined is None:
            return None
        homography = refined
    return homography


def _patch_centroid(
    rectified: np.ndarray, coverage: np.ndarray, centre: tuple[float, float], scale: int
) -> tuple[float, float] | None:
    """The centroid (rectified pixels) of the patch around ``centre``: the
    connected region of pixels within a quarter of its level of the
    colour at its middle."""
    import cv2

    reach = round(0.75 * scale)
    x, y = round(centre[0]), round(centre[1])
    x0, y0 = x - reach, y - reach
    window = rectified[y0 : y + reach + 1, x0 : x + reach + 1]
    if window.shape[:2] != (2 * reach + 1, 2 * reach + 1):
        return None
    if not coverage[y0 : y + reach + 1, x0 : x + reach + 1].all():
        return None
    core = max(1, round(0.1 * scale))
    middle = window[reach - core : reach + core + 1, reach - core : reach + core + 1]
    colour = np.median(middle.reshape(-1, 3), axis=0)
    distance = np.abs(window - colour).sum(axis=2) / max(float(colour.sum()), 1e-4)
    mask = (distance < 0.25).astype(np.uint8)
    _, labels = cv2.connectedComponents(mask, connectivity=4)
    label = labels[reach, reach]
    if label == 0:
        return None
    region = labels == label
    ys, xs = np.nonzero(region)
    touches = xs.min() == 0 or ys.min() == 0 or xs.max() == 2 * reach or ys.max() == 2 * reach
    area = region.sum() / scale**2
    if touches or not 0.25 <= area <= 1.0:
        return None
    return float(xs.mean() + x0), float(ys.mean() + y0)


def _robust_homography(grid: np.ndarray, located: np.ndarray, pitch: float) -> np.ndarray | None:
    """Least squares, dropping points far off the fit until none is."""
    import cv2

    keep = np.ones(len(grid), bool)
    for _ in range(5):
        if keep.sum() < 12:
            return None
        homography, _ = cv2.findHomography(grid[keep], located[keep], 0)
        if homography is None:
            return None
        residual = np.linalg.norm(_apply(homography, grid) - located, axis=1)
        limit = max(3 * float(np.median(residual[keep])), 0.03 * pitch)
        if (residual[keep] <= limit).all():
            result: np.ndarray = homography
            return result
        keep &= residual <= limit
    return None


def _pixels_per_pitch_raw(homography: np.ndarray) -> float:
    """The chart's pitch in photograph pixels, at its smallest along the
    first row and column."""
    corners = _apply(homography, np.array([[0, 0], [COLUMNS - 1, 0], [0, ROWS - 1]], float))
    return float(
        min(
            np.linalg.norm(corners[1] - corners[0]) / (COLUMNS - 1),
            np.linalg.norm(corners[2] - corners[0]) / (ROWS - 1),
        )
    )


def colour_proxies(photo: np.ndarray) -> Iterator[np.ndarray]:
    """8-bit BGR pictures for the detector, in colour: the photograph
    sRGB-encoded with its 99.5th percentile as white, then brighter (a
    white page or a screen in the frame can leave the chart dark)."""
    from calibration.tone import srgb_encode

    photo = np.asarray(photo, dtype=np.float32)
    brightest = photo.max(axis=2)
    for percentile in (99.5, 90.0):
        top = float(np.percentile(brightest, percentile))
        if top <= 0:
            continue
        encoded = srgb_encode(np.clip(photo / top, 0.0, 1.0))
        yield np.ascontiguousarray(np.round(encoded[..., ::-1] * 255).astype(np.uint8))


def proposals(proxy: np.ndarray, count: int = 3) -> list[np.ndarray]:
    """The charts ``cv2.mcc`` proposes: each its 24 patch quads in chart order."""
    import cv2

    mcc: Any = cv2.mcc  # the stubs lag the 5.x module
    detector = mcc.CCheckerDetector_create()
    detector.setColorChartType(mcc.MCC24)
    if not detector.process(proxy, count):
        return []
    found = []
    for checker in detector.getListColorChecker():
        quads = np.asarray(checker.getColorCharts(), dtype=np.float64).reshape(-1, 4, 2)
        if len(quads) == PATCHES:
            found.append(quads)
    return found


@dataclass(frozen=True)
class ChartReading:
    """A verified ColorChecker: its 24 patches' robust means and spreads
    (linear camera RGB, the chart's order: 1 dark skin ... 24 black), the
    sampled squares' centres and corners in the photograph, and the
    verification's 3 x 3 fit residuals (ΔE00)."""

    name: str
    patches: np.ndarray  # (24, 3)
    spreads: np.ndarray  # (24, 3)
    centres: np.ndarray  # (24, 2)
    squares: np.ndarray  # (24, 4, 2)
    homography: np.ndarray  # chart grid -> photograph
    fit_mean: float
    fit_max: float
    placement: str

    def to_json(self) -> dict[str, Any]:
        """What ``--chart --json`` prints: ``patches`` in the chart's order."""

        def rounded(values: np.ndarray) -> list[list[float]]:
            return [[round(float(v), 6) for v in row] for row in values]

        return {
            "photo": self.name,
            "patches": rounded(self.patches),
            "spreads": rounded(self.spreads),
            "names": patch_names(),
            "centres": [[round(float(v), 2) for v in point] for point in self.centres],
            "placement": self.placement,
            "fit_delta_e00": {"mean": round(self.fit_mean, 3), "max": round(self.fit_max, 3)},
        }

    def table(self) -> str:
        """The patches as a table for a person."""
        lines = [
            f"{self.name}: ColorChecker found and verified ({self.placement}; one 3 x 3 camera "
            f"matrix fits it to ΔE00 mean {self.fit_mean:.2f}, max {self.fit_max:.2f})",
            f"{'':>3} {'patch':<16} {'R':>9} {'G':>9} {'B':>9}   {'x':>7} {'y':>7}"
            "   (linear camera RGB; centre in pixels)",
        ]
        for number, (name, rgb, centre) in enumerate(
            zip(patch_names(), self.patches, self.centres, strict=True), 1
        ):
            values = " ".join(f"{v:9.5f}" for v in rgb)
            lines.append(f"{number:>3} {name:<16} {values}   {centre[0]:7.1f} {centre[1]:7.1f}")
        return "\n".join(lines)

    def sample(self, image: np.ndarray) -> np.ndarray:
        """The same squares' robust means ``(24, 3)`` in another image of
        the same geometry (the photograph flat-fielded, say)."""
        cells = sample_cells(image, self.homography)
        rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
        result: np.ndarray = cells.means[rows + 1, columns + 1]
        return result


def _square_corners(homography: np.ndarray, placement: Placement) -> np.ndarray:
    grid = np.stack([placement.columns - 1.0, placement.rows - 1.0], axis=1)
    offsets = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * HALF_SIDE
    corners = (grid[:, None, :] + offsets[None]).reshape(-1, 2)
    return _apply(homography, corners).reshape(PATCHES, 4, 2)


def _grid_in_chart_order(homography: np.ndarray, placement: Placement) -> np.ndarray:
    """The homography from the chart's own grid (its patch k at (k % 6,
    k // 6)) to the photograph for a believed placement: chart grid point
    -> proposal grid point -> photograph."""
    import cv2

    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    own = np.stack([columns, rows], axis=1).astype(np.float64)
    there = np.stack([placement.columns - 1.0, placement.rows - 1.0], axis=1)
    relabel, _ = cv2.findHomography(own, there, 0)
    result: np.ndarray = homography @ relabel
    return result


@dataclass(frozen=True)
class Search:
    """Every placement judged on every proposal, and the one believed."""

    verdicts: list[tuple[Cells, Verdict]]
    believed: tuple[Cells, Verdict] | None
    ambiguous: bool
    # How the believed chart lay on the proposal it was found on.
    found_as: str = ""
    # Placements believed on their proposal but not once settled (blurred,
    # say): what speaks for the photograph when nothing else is believed.
    unsettled: tuple[Verdict, ...] = ()


def search(photo: np.ndarray, encoding: str = "linear") -> Search:
    """Proposals, from ``cv2.mcc`` on each colour proxy and then from
    lattices of patch-like squares, every placement on each judged, until
    one placement alone is believed."""
    verdicts: list[tuple[Cells, Verdict]] = []
    unsettled: list[Verdict] = []
    seen: list[np.ndarray] = []
    for homography in _proposed_grids(photo):
        refined = refine_grid(photo, homography)
        if refined is None or any(_same_cells(refined, h) for h in seen):
            continue
        seen.append(refined)
        judged = _judge_all(photo, refined, encoding)
        verdicts += judged
        good = [v for v in judged if v[1].believed]
        if len(good) > 1:
            return Search(verdicts, None, True)
        if not good:
            continue
        settled = _settle(photo, *good[0], encoding)
        if settled is not None and settled[1].believed:
            return Search(verdicts, settled, False, good[0][1].placement.describe())
        if settled is None:
            settled = (good[0][0], replace(good[0][1], located=False))
        unsettled.append(settled[1])
        verdicts.append(settled)
    return Search(verdicts, None, False, unsettled=tuple(unsettled))


# A believed grid has settled when refining it again moves no patch by
# more than this share of a pitch.
SETTLED = 0.05


def _settle(
    photo: np.ndarray, cells: Cells, verdict: Verdict, encoding: str
) -> tuple[Cells, Verdict] | None:
    """The believed placement's grid refined on the chart's own patches,
    labelled as the chart is, until it no longer moves, and judged again:
    a proposal far off in scale or perspective can be believed with its
    squares a fifth of a pitch off the patches' centres, which refining
    it on the right labels corrects; and the chart's blur measured on its
    settled edges. ``None`` when it does not settle."""
    identity = placements()[0]
    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    grid = np.stack([columns, rows], axis=1).astype(float)
    homography = _grid_in_chart_order(cells.homography, verdict.placement)
    for _ in range(3):
        refined = refine_grid(photo, homography)
        if refined is None:
            return None
        moved = np.linalg.norm(_apply(refined, grid) - _apply(homography, grid), axis=1).max()
        homography = refined
        if moved < SETTLED * _pixels_per_pitch_raw(refined):
            settled = sample_cells(photo, homography, encoding)
            fit = fit_errors(settled.means[identity.rows, identity.columns])
            blur, bleeding = measure_blur(photo, homography)
            again = replace(judge(settled, identity, fit), blur=blur, bleeding=bleeding)
            return settled, again
    return None


def measure_blur(photo: np.ndarray, homography: np.ndarray) -> tuple[float, float]:
    """The chart's blur from its patches' edges (a chart grid in its own
    order): across each side of each patch, the brightness profile from
    the patch's middle to the middle of the gap; the edge where it falls
    fastest, and its width (the fall over the steepest slope: sigma times
    the root of two pi for a blurred step). Returns the median sigma in
    pitches and the share of the neighbour it mixes into the edge of the
    sampled square, from the median distance of the edges beyond it."""
    from statistics import NormalDist

    scale = _pixels_per_pitch(homography)
    rectified, _ = _rectify(np.asarray(photo, dtype=np.float32), homography, scale)
    brightness = rectified.mean(axis=2)
    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    sigmas, edges = [], []
    reach, across = round(0.5 * scale), max(1, round(0.15 * scale))
    for row, column in zip(rows + 1, columns + 1, strict=True):
        y, x = round((row + 0.5) * scale), round((column + 0.5) * scale)
        window = brightness[y - reach : y + reach + 1, x - reach : x + reach + 1]
        if window.shape != (2 * reach + 1, 2 * reach + 1):
            continue
        middle = window[reach - across : reach + across + 1]
        centre = window[:, reach - across : reach + across + 1]
        for profile in (
            middle[:, reach:].mean(axis=0),
            middle[:, reach::-1].mean(axis=0),
            centre[reach:].mean(axis=1),
            centre[reach::-1].mean(axis=1),
        ):
            found = _edge(profile)
            if found is not None:
                edges.append(found[0] / scale)
                sigmas.append(found[1] / scale)
    if len(sigmas) < 8:
        # A chart with no edges to tell from its gaps is too blurred to read.
        return float("nan"), 1.0
    sigma, edge = float(np.median(sigmas)), float(np.median(edges))
    bleeding = 1 - NormalDist().cdf((edge - HALF_SIDE) / max(sigma, 1e-6))
    return sigma, bleeding


def _edge(profile: np.ndarray) -> tuple[float, float] | None:
    """Where a profile from a patch's middle outward falls (or rises)
    fastest, and the blur sigma its width says, in rectified pixels;
    ``None`` when the patch hardly differs from the gap."""
    step = float(profile[0] - profile[-1])
    if abs(step) < 0.1 * max(float(np.abs(profile).max()), 1e-6):
        return None
    slope = -np.diff(profile) * np.sign(step)
    steepest = int(np.argmax(slope))
    if slope[steepest] <= 0:
        return None
    width = float(np.clip(slope, 0, None).sum() / slope[steepest])
    return steepest + 1.0, width / np.sqrt(2 * np.pi)


def _proposed_grids(photo: np.ndarray) -> Iterator[np.ndarray]:
    """Grid homographies, the likeliest first: mcc's (on the photograph
    as it is, then brightened), then the lattices' (only if mcc's fail:
    they take longer)."""
    from calibration import lattice

    for proxy in colour_proxies(photo):
        for quads in proposals(proxy):
            homography = grid_homography(quads)
            if homography is not None:
                yield homography
    for proxy in colour_proxies(photo):
        yield from lattice.proposals(proxy)


def _same_cells(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two grids put their 24 patches on the same places in the
    photograph, in whatever order (a grid turned half round, say)."""
    rows, columns = np.divmod(np.arange(PATCHES), COLUMNS)
    grid = np.stack([columns, rows], axis=1).astype(float)
    here, there = _apply(a, grid), _apply(b, grid)
    distance = np.linalg.norm(here[:, None] - there[None], axis=2).min(axis=1)
    return bool((distance < 0.1 * _pixels_per_pitch_raw(a)).all())


def _judge_all(
    photo: np.ndarray, homography: np.ndarray, encoding: str
) -> list[tuple[Cells, Verdict]]:
    cells = sample_cells(photo, homography, encoding)
    tried = placements()
    usable = [
        p
        for p in tried
        if (p.rows >= 0).all()
        and (p.rows < GRID_ROWS).all()
        and (p.columns >= 0).all()
        and (p.columns < GRID_COLUMNS).all()
    ]
    fits = fit_errors(np.stack([cells.means[p.rows, p.columns] for p in usable]))
    return [(cells, judge(cells, p, fit)) for p, fit in zip(usable, fits, strict=True)]


def find_chart(
    photo: np.ndarray, name: str, encoding: str = "linear", diagnostics: Path | None = None
) -> ChartReading:
    """The verified ColorChecker in ``photo`` (``(h, w, 3)`` linear; an
    ``encoding`` of ``srgb`` says it was decoded from 8-bit codes), or
    :class:`ChartError` naming ``name`` and what failed, exposure
    included. With ``diagnostics`` (a folder) the squares are drawn into
    ``NAME-chart.png`` there, whether the chart is believed or not."""
    found = search(photo, encoding)
    drawing = None
    if diagnostics is not None and found.verdicts:
        drawing = _draw(photo, found, diagnostics, name)
    if found.believed is None:
        reason = _reason(found)
        if drawing is not None:
            reason += f" (the squares tried are drawn in {drawing})"
        elif found.verdicts:
            reason += " (--diagnostics DIR draws the squares tried)"
        raise ChartError(f"{name}: {reason}", found_nothing=not found.verdicts)
    cells, verdict = found.believed
    _check_exposure(cells, verdict.placement, name)
    placement = verdict.placement
    r, c = placement.rows, placement.columns
    squares = _square_corners(cells.homography, placement)
    return ChartReading(
        name,
        cells.means[r, c],
        cells.spreads[r, c],
        squares.mean(axis=1),
        squares,
        _grid_in_chart_order(cells.homography, placement),
        verdict.fit_mean,
        verdict.fit_max,
        found.found_as,
    )


def measure_chart(
    path: Path, encoding: str = "auto", diagnostics: Path | None = None
) -> ChartReading:
    """``portray calibrate --chart``: the photograph read strictly (a
    damaged file is refused as such) and its ColorChecker found and
    verified. An 8-bit photograph is made linear by the camera's tone
    curve estimated from the chart's grey row (:mod:`calibration.tone`),
    as ``--photos`` reads it (there without a flat field to correct the
    lens's fall-off across the row)."""
    from calibration.photos import read_photo
    from calibration.tone import FIT_LIMIT, GREY_PATCHES, estimate_tone_curve

    photo, decoded = read_photo(path, encoding)
    reading = find_chart(photo, path.name, decoded, diagnostics)
    if decoded != "srgb" or encoding != "auto":
        return reading
    codes, _ = read_photo(path, "linear")
    tone = estimate_tone_curve(reading.sample(codes)[list(GREY_PATCHES)])
    if tone.is_srgb or tone.residual > FIT_LIMIT:
        return reading
    return find_chart(tone.linear(codes), path.name, decoded, diagnostics)


def _reason(found: Search) -> str:
    if found.ambiguous:
        return (
            "the ColorChecker found fits more than one way (a decoy grid beside it?); "
            "photograph it alone"
        )
    if not found.verdicts:
        return "no ColorChecker found (is the whole chart in the picture, sharp and lit?)"
    # A chart believed but for what settling found (blur) says so.
    if found.unsettled:
        return "the ColorChecker found fails verification: " + found.unsettled[0].failure()
    # The detector's own placement speaks first: if it runs off the
    # frame, the chart does.
    first = found.verdicts[0][1]
    if not first.inside:
        return first.failure()
    closest = _closest(found)[1]
    if closest.clipped:
        return closest.failure()  # not a misreading: too much light
    return "the ColorChecker found fails verification: " + closest.failure()


def _closest(found: Search) -> tuple[Cells, Verdict]:
    """The placement closest to passing: inside the frame, uniform, and
    the best colour fit."""
    inside = [item for item in found.verdicts if item[1].inside] or found.verdicts
    return min(inside, key=lambda item: (len(item[1].uneven) > 0, item[1].fit_mean))


def _check_exposure(cells: Cells, placement: Placement, name: str) -> None:
    """Underexposure judged on the chart's white patch, as overexposure is
    on its patches (:class:`Verdict`), not on the frame: a white page or a
    screen beside the chart may well be at white, or a dark table fill it."""
    r, c = placement.rows, placement.columns
    white = float(cells.means[r[18], c[18]].max())
    if white < 0.1:
        raise ChartError(
            f"{name}: the ColorChecker's white patch reaches only {white:.1%} of full scale: "
            "underexposed; photograph it with more exposure"
        )


def _draw(photo: np.ndarray, found: Search, folder: Path, name: str) -> Path:
    """The photograph with the 24 squares of the believed placement (or,
    when none is, of the detector's own placement if it runs off the
    frame, else of the placement closest to passing) drawn and numbered
    1-24: green when uniform, red when not."""
    import cv2

    from portray.imageio import write_image

    picture = next(colour_proxies(photo), None)
    picture = np.zeros((*photo.shape[:2], 3), np.uint8) if picture is None else picture.copy()
    chosen = found.believed
    if chosen is None:
        first = found.verdicts[0]
        chosen = first if not first[1].inside else _closest(found)
    cells, verdict = chosen
    thickness = max(1, round(min(picture.shape[:2]) / 600))
    squares = _square_corners(cells.homography, verdict.placement)
    for number, square in enumerate(squares, 1):
        colour = (0, 0, 255) if number in verdict.uneven else (0, 255, 0)
        cv2.polylines(picture, [np.round(square).astype(np.int32)], True, colour, thickness)
        x, y = square.mean(axis=0)
        cv2.putText(
            picture,
            str(number),
            (int(x) - 6 * thickness, int(y) + 4 * thickness),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4 * thickness,
            (255, 255, 255),
            thickness,
        )
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{Path(name).stem}-chart.png"
    write_image(path, np.ascontiguousarray(picture[..., ::-1]))
    return path
