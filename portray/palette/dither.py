"""DITHER (report section 2.3): a full-colour picture on an 8-bit frame
buffer through a fixed palette of 216 equally spaced colours, six code
levels per channel (0, 51, ..., 255), with clustered-dot ordered
dithering: within each 4 x 4 cell the pixels switch to the next level up
in a spiral from the centre, so that the cell reads as a dot that grows
with the shade and the eye blends it into the shade between two levels.

The fraction of the way between two levels is taken in light, through
the display's transfer curve, not in code values: the eye averages
light, so the cell's mean light is then the source pixel's light.
Optionally Floyd-Steinberg error diffusion replaces the ordered pattern.
"""

from __future__ import annotations

import numpy as np

from portray.display.profile import DeviceProfile
from portray.display.transfer import decode
from portray.palette.indexed import IndexedImage, table_of

LEVELS = 6
STEP = 255 // (LEVELS - 1)

# Clustered-dot threshold order for a 4 x 4 cell: the dot starts at the
# centre and spirals outward (Foley, van Dam et al., "ordered dither").
CLUSTERED_DOT = np.array(
    [
        [12, 5, 6, 13],
        [4, 0, 1, 7],
        [11, 3, 2, 8],
        [15, 10, 9, 14],
    ]
)
THRESHOLDS = (CLUSTERED_DOT + 0.5) / CLUSTERED_DOT.size


def dither_palette() -> np.ndarray:
    """The 216 colours, index ``36 r + 6 g + b`` for levels ``r, g, b``."""
    levels = np.arange(LEVELS) * STEP
    red, green, blue = np.meshgrid(levels, levels, levels, indexing="ij")
    return np.stack([red.ravel(), green.ravel(), blue.ravel()], axis=-1).astype(np.uint8)


def _fraction_tables(profile: DeviceProfile) -> list[np.ndarray]:
    """Per channel, for each code 0-255: the fraction of the light step
    from the level below to the level above."""
    codes = np.arange(256)
    below = np.minimum(codes // STEP, LEVELS - 2)
    tables = []
    for transfer in profile.transfers:
        light = decode(codes / 255.0, transfer)
        low, high = light[below * STEP], light[(below + 1) * STEP]
        tables.append((light - low) / (high - low))
    return tables


def ordered_dither(codes: np.ndarray, profile: DeviceProfile, first_row: int = 0) -> IndexedImage:
    """Clustered-dot ordered dithering of ``(height, width, 3)`` uint8 code
    values onto the 216-colour palette; ``codes`` may be a band of a
    picture starting at row ``first_row`` (the pattern follows the
    picture's rows, so bands give the whole picture's indices)."""
    codes = np.asarray(codes, dtype=np.uint8)
    height, width, _ = codes.shape
    rows, columns = np.indices((height, width))
    rows += first_row
    threshold = THRESHOLDS[rows % 4, columns % 4]
    levels = np.empty((height, width, 3), dtype=np.int64)
    for channel, fractions in enumerate(_fraction_tables(profile)):
        value = codes[..., channel].astype(np.int64)
        below = np.minimum(value // STEP, LEVELS - 2)
        levels[..., channel] = below + (fractions[value] > threshold)
    indices = (36 * levels[..., 0] + 6 * levels[..., 1] + levels[..., 2]).astype(np.uint8)
    return IndexedImage(indices, table_of(dither_palette()), LEVELS**3)


def diffused_dither(codes: np.ndarray) -> IndexedImage:
    """Floyd-Steinberg error diffusion onto the 216-colour palette."""
    from portray.palette.mapping import diffuse

    palette = dither_palette()
    indices = diffuse(codes, palette)
    return IndexedImage(indices, table_of(palette), LEVELS**3)
