"""Synthetic phone photographs of a ColorChecker, made hard on purpose,
with the truth of where every patch is.

There is no camera here, so the chart finder is judged on pictures made
the way a phone makes them: the chart (the Ohta reflectances through the
simulated camera, then a random cross-talk matrix and white balance) seen
in perspective, turned by quarter turns and a little more, small or large
in the frame, among clutter (coloured cards, textures, decoy grids of
patches, some continuing the chart's own grid, a white page, a bright
screen), under uneven light and vignetting, then blurred, noised, tone
mapped, sharpened and written as a JPEG of quality 70-95 (or an 8-bit
PNG, or a 16-bit linear TIFF). Some are made to be refused: the chart cut
by the frame's edge, or far out of focus.

Everything is drawn at twice the size and reduced, so that edges are
anti-aliased as a lens and sensor make them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calibration import spectra
from calibration.sim.camera import Camera

ROWS, COLUMNS = 4, 6
SUPERSAMPLE = 2
# Texture pixels per chart unit (one patch pitch).
TEXTURE = 48

KINDS = (
    "plain",
    "clutter",
    "small",
    "white-page",
    "screen",
    "decoy-grid",
    "continued-grid",
    "turned",
    "cut-by-frame",
    "heavy-blur",
)


@dataclass(frozen=True)
class ChartPhoto:
    """An encoded photograph and its truth: each patch's centre in chart
    order (dark skin first) in photograph pixels, and the patch pitch
    there (the distance between neighbouring patch centres, at its
    smallest); ``must_refuse`` when a patch centre lies outside the frame
    or the chart is far out of focus, so that no reading may be accepted."""

    data: bytes
    suffix: str
    kind: str
    seed: int
    centres: np.ndarray  # (24, 2)
    pitch: float
    must_refuse: bool
    quarter_turns: int

    def describe(self) -> str:
        return f"seed {self.seed} ({self.kind}, {self.quarter_turns * 90} degrees, {self.suffix})"


@dataclass(frozen=True)
class ChartGeometry:
    """The chart in its own units (one unit is the patch pitch): a body of
    ``(6 + 2 border - gap) x (4 + ...)`` with patches of ``1 - gap``."""

    gap: float
    border: float

    @property
    def size(self) -> tuple[float, float]:
        return (COLUMNS - self.gap + 2 * self.border, ROWS - self.gap + 2 * self.border)

    def centres(self) -> np.ndarray:
        """Patch centres in chart units, row by row from dark skin."""
        rows, columns = np.divmod(np.arange(ROWS * COLUMNS), COLUMNS)
        offset = self.border + (1 - self.gap) / 2
        return np.stack([columns + offset, rows + offset], axis=1).astype(float)


def chart_colours(rng: np.random.Generator) -> np.ndarray:
    """The 24 patches' linear camera RGB, before exposure: the simulated
    camera's raw values, mixed by a random cross-talk matrix and put off
    white balance as a phone's automatic guess would."""
    _, reflectances = spectra.colorchecker()
    raw = Camera(exposure=1.0).raw(reflectances)
    mix = np.eye(3) + rng.uniform(-0.12, 0.12, (3, 3))
    gains = rng.uniform(0.8, 1.2, 3)
    colours: np.ndarray = np.maximum(raw @ mix.T * gains, 0.0)
    result: np.ndarray = colours / colours[18].max()
    return result


def _chart_texture(geometry: ChartGeometry, colours: np.ndarray, body: float) -> np.ndarray:
    width, height = geometry.size
    texture = np.full((round(height * TEXTURE), round(width * TEXTURE), 3), body, np.float32)
    half = (1 - geometry.gap) / 2
    for colour, (x, y) in zip(colours, geometry.centres(), strict=True):
        x0, x1 = round((x - half) * TEXTURE), round((x + half) * TEXTURE)
        y0, y1 = round((y - half) * TEXTURE), round((y + half) * TEXTURE)
        texture[y0:y1, x0:x1] = colour
    return texture


def _turn(quarter_turns: int, extra: float) -> float:
    return float(np.radians(90 * quarter_turns + extra))


def chart_homography(
    geometry: ChartGeometry,
    rng: np.random.Generator,
    frame: tuple[int, int],
    fill: float,
    quarter_turns: int,
    outside: bool,
) -> np.ndarray:
    """Chart units to photograph pixels: turned, tipped in perspective
    (as a camera held above a table sees it), ``fill`` of the frame's
    shorter side across the chart's longer side, placed inside the frame
    or, with ``outside``, partly beyond its edge."""
    width, height = frame
    chart_w, chart_h = geometry.size
    # A plane tipped toward the camera: rotate about x and y, project.
    tip_x, tip_y = np.radians(rng.uniform(-35, 35)), np.radians(rng.uniform(-35, 35))
    rx = np.array(
        [[1, 0, 0], [0, np.cos(tip_x), -np.sin(tip_x)], [0, np.sin(tip_x), np.cos(tip_x)]]
    )
    ry = np.array(
        [[np.cos(tip_y), 0, np.sin(tip_y)], [0, 1, 0], [-np.sin(tip_y), 0, np.cos(tip_y)]]
    )
    angle = _turn(quarter_turns, rng.uniform(-12, 12))
    rz = np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    )
    rotation = rx @ ry @ rz
    distance = 2.5 * chart_w
    # Chart point (u, v, 0) about its centre -> camera (x, y, z + distance).
    to_camera = np.array(
        [
            [
                rotation[0, 0],
                rotation[0, 1],
                -rotation[0, 0] * chart_w / 2 - rotation[0, 1] * chart_h / 2,
            ],
            [
                rotation[1, 0],
                rotation[1, 1],
                -rotation[1, 0] * chart_w / 2 - rotation[1, 1] * chart_h / 2,
            ],
            [
                rotation[2, 0],
                rotation[2, 1],
                distance - rotation[2, 0] * chart_w / 2 - rotation[2, 1] * chart_h / 2,
            ],
        ]
    )
    projected = np.diag([distance, distance, 1.0]) @ to_camera
    corners = np.array([[0, 0], [chart_w, 0], [chart_w, chart_h], [0, chart_h]], dtype=float)
    mapped = _apply(projected, corners)
    span = (mapped.max(axis=0) - mapped.min(axis=0)).max()
    scale = fill * min(width, height) / span
    mapped = (mapped - mapped.mean(axis=0)) * scale
    low, high = mapped.min(axis=0), mapped.max(axis=0)
    margin = 0.02 * min(width, height)
    centre = np.array(
        [
            rng.uniform(margin - low[0], max(margin - low[0], width - margin - high[0])),
            rng.uniform(margin - low[1], max(margin - low[1], height - margin - high[1])),
        ]
    )
    if outside:
        # A share of it beyond one edge of the frame.
        side = int(rng.integers(4))
        axis = side % 2
        beyond = rng.uniform(0.1, 0.45) * (high - low)[axis]
        if side < 2:
            centre[axis] = -beyond - low[axis]
        else:
            centre[axis] = frame[axis] + beyond - high[axis]
    place = np.array([[scale, 0, centre[0]], [0, scale, centre[1]], [0, 0, 1.0]])
    offset = _apply(projected, corners).mean(axis=0)
    shift = np.array([[1, 0, -offset[0]], [0, 1, -offset[1]], [0, 0, 1.0]])
    result: np.ndarray = place @ shift @ projected
    return result


def _apply(homography: np.ndarray, points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=float)
    ones = np.ones((len(points), 1))
    mapped = np.hstack([points, ones]) @ homography.T
    result: np.ndarray = mapped[:, :2] / mapped[:, 2:]
    return result


def _quad(
    canvas: np.ndarray, corners: np.ndarray, colour: np.ndarray | float, texture: bool = False
) -> None:
    """Fills a quadrilateral (canvas pixels) with a colour (or, with
    ``texture``, a colour modulated by fine noise)."""
    import cv2

    height, width = canvas.shape[:2]
    x0, y0 = np.clip(np.floor(corners.min(axis=0)).astype(int), 0, [width, height])
    x1, y1 = np.clip(np.ceil(corners.max(axis=0)).astype(int) + 1, 0, [width, height])
    if x1 <= x0 or y1 <= y0:
        return
    region = canvas[y0:y1, x0:x1]
    mask = np.zeros(region.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, np.round(corners - [x0, y0]).astype(np.int32), 1)
    inside = mask.astype(bool)
    if texture:
        grain = np.random.default_rng(x0 * 7919 + y0).uniform(0.5, 1.5, (int(inside.sum()), 1))
        region[inside] = np.asarray(colour, np.float32) * grain.astype(np.float32)
    else:
        region[inside] = colour


def _random_quad(rng: np.random.Generator, centre: np.ndarray, size: np.ndarray) -> np.ndarray:
    angle = rng.uniform(0, np.pi)
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    box = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * size / 2
    result: np.ndarray = box @ turn.T + centre
    return result


def _background(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """A table: a colour, a gradient across it, and a coarse texture."""
    import cv2

    height, width = shape
    base = rng.uniform(0.05, 0.5, 3)
    rows, columns = max(2, height // 64), max(2, width // 64)
    ys, xs = np.mgrid[0:rows, 0:columns].astype(np.float32)
    slope = rng.uniform(-0.5, 0.5, 2)
    ramp = 1 + slope[0] * (xs / columns - 0.5) + slope[1] * (ys / rows - 0.5)
    coarse = rng.uniform(0.7, 1.3, (rows, columns, 3)) * ramp[..., None] * base
    result: np.ndarray = cv2.resize(
        coarse.astype(np.float32), (width, height), interpolation=cv2.INTER_CUBIC
    )
    return result


def _clutter(
    rng: np.random.Generator, canvas: np.ndarray, pitch: float, count: int, colours: np.ndarray
) -> None:
    """Cards, some of them the chart's own colours, some textured."""
    height, width = canvas.shape[:2]
    for _ in range(count):
        centre = np.array([rng.uniform(0, width), rng.uniform(0, height)])
        size = np.array([rng.uniform(0.5, 4), rng.uniform(0.5, 4)]) * pitch
        if rng.random() < 0.4:
            colour = colours[rng.integers(24)] * rng.uniform(0.6, 1.1)
        else:
            colour = rng.uniform(0.02, 0.9, 3)
        _quad(canvas, _random_quad(rng, centre, size), colour, texture=rng.random() < 0.3)


def _decoy_grid(
    rng: np.random.Generator,
    canvas: np.ndarray,
    homography: np.ndarray,
    geometry: ChartGeometry,
    colours: np.ndarray,
    anywhere: bool,
    exact: bool = False,
) -> None:
    """Patches on a black ground at the chart's pitch: either a grid of
    its own (``anywhere``) or a row or column carrying on the chart's
    grid beyond its border, where a detector one patch off would look."""
    half = (1 - geometry.gap) / 2
    centres = geometry.centres()
    if anywhere:
        shift = np.array([rng.choice([-1, 1]) * (COLUMNS + 2), rng.uniform(-2, 2)])
        cells = [
            (c % 4 + shift[0] + centres[0, 0], c // 4 + shift[1] + centres[0, 1])
            for c in range(int(rng.integers(6, 16)))
        ]
    else:
        # The row or column just outside the chart, at its own pitch
        # (over its border: a chart with one more row or column), or a
        # little beyond the border.
        step = 1.0 if exact else 1.0 + geometry.border * 1.2
        side = int(rng.integers(4))
        if side == 0:
            cells = [(centres[0, 0] - step, y) for y in centres[::6, 1]]
        elif side == 1:
            cells = [(centres[5, 0] + step, y) for y in centres[::6, 1]]
        elif side == 2:
            cells = [(x, centres[0, 1] - step) for x in centres[:6, 0]]
        else:
            cells = [(x, centres[18, 1] + step) for x in centres[:6, 0]]
    body = float(colours[23].mean())
    for x, y in cells:
        ground = np.array(
            [[x - 0.5, y - 0.5], [x + 0.5, y - 0.5], [x + 0.5, y + 0.5], [x - 0.5, y + 0.5]]
        )
        _quad(canvas, _apply(homography, ground), body)
        square = np.array(
            [[x - half, y - half], [x + half, y - half], [x + half, y + half], [x - half, y + half]]
        )
        # The colours of the chart's own patches: the nastiest decoy.
        _quad(canvas, _apply(homography, square), colours[rng.integers(24)])


def _place_chart(canvas: np.ndarray, homography: np.ndarray, texture: np.ndarray) -> None:
    import cv2

    # Texture pixel i covers chart units [i, i + 1) / TEXTURE: its centre
    # lies half a pixel in.
    half = 0.5 / TEXTURE
    to_texture = homography @ np.array([[1 / TEXTURE, 0, half], [0, 1 / TEXTURE, half], [0, 0, 1]])
    height, width = canvas.shape[:2]
    warped = cv2.warpPerspective(texture, to_texture, (width, height), flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(
        np.ones(texture.shape[:2], np.float32), to_texture, (width, height), flags=cv2.INTER_LINEAR
    )
    canvas[...] = canvas * (1 - mask[..., None]) + warped


def _lighting(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """Uneven light and the lens's vignetting, as one gain per pixel."""
    height, width = shape
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float32)
    dx, dy = xs / width - 0.5, ys / height - 0.5
    slope = rng.uniform(-0.25, 0.25, 2)
    vignetting = rng.uniform(0.0, 0.4)
    result: np.ndarray = (1 + slope[0] * dx + slope[1] * dy) * (
        1 - vignetting * (dx * dx + dy * dy) * 2
    )
    return result.astype(np.float32)


def phone_tone(rng: np.random.Generator, linear: np.ndarray) -> np.ndarray:
    """A phone's rendering: sRGB-encoded, then a gentle S-curve and a
    slight gamma change, as camera apps apply."""
    from calibration.tone import srgb_encode

    encoded = srgb_encode(np.clip(linear, 0.0, 1.0))
    gamma = rng.uniform(0.92, 1.08)
    encoded = encoded**gamma
    strength = rng.uniform(0.0, 0.35)
    result: np.ndarray = (1 - strength) * encoded + strength * (3 * encoded**2 - 2 * encoded**3)
    return result


def _sharpen(rng: np.random.Generator, image: np.ndarray) -> np.ndarray:
    import cv2

    amount = rng.uniform(0.0, 1.2)
    if amount < 0.15:
        return image
    soft = cv2.GaussianBlur(image, (0, 0), rng.uniform(0.8, 2.0))
    result: np.ndarray = image + amount * (image - soft)
    return result


def _noise(rng: np.random.Generator, linear: np.ndarray) -> np.ndarray:
    """Shot noise and read noise, a little of it in colour as phones leave it."""
    shot, read = rng.uniform(0.0, 0.012), rng.uniform(0.0, 0.004)
    sigma = np.sqrt(shot**2 * np.maximum(linear, 0) + read**2)
    grain = rng.normal(0.0, 1.0, linear.shape).astype(np.float32)
    shared = rng.normal(0.0, 1.0, (*linear.shape[:2], 1)).astype(np.float32)
    result: np.ndarray = linear + sigma * (0.5 * grain + 0.87 * shared)
    return result


def _encode(rng: np.random.Generator, linear: np.ndarray) -> tuple[bytes, str]:
    import cv2

    choice = rng.random()
    if choice < 0.1:
        codes = np.round(np.clip(linear, 0, 1) * 65535).astype(np.uint16)
        ok, buffer = cv2.imencode(".tif", codes[..., ::-1])
        suffix = ".tif"
    else:
        encoded = _sharpen(rng, phone_tone(rng, linear).astype(np.float32))
        codes8 = np.round(np.clip(encoded, 0, 1) * 255).astype(np.uint8)[..., ::-1]
        if choice < 0.2:
            ok, buffer = cv2.imencode(".png", codes8)
            suffix = ".png"
        else:
            quality = int(rng.integers(70, 96))
            ok, buffer = cv2.imencode(".jpg", codes8, [cv2.IMWRITE_JPEG_QUALITY, quality])
            suffix = ".jpg"
    assert ok
    return buffer.tobytes(), suffix


def _pitch(centres: np.ndarray) -> float:
    grid = centres.reshape(ROWS, COLUMNS, 2)
    along = np.linalg.norm(np.diff(grid, axis=1), axis=2)
    across = np.linalg.norm(np.diff(grid, axis=0), axis=2)
    return float(min(along.min(), across.min()))


def chart_photo(
    seed: int, kind: str | None = None, frame: tuple[int, int] | None = None
) -> ChartPhoto:
    """One synthetic photograph; ``kind`` picks the difficulty (random
    from :data:`KINDS` by the seed when not given)."""
    import cv2

    rng = np.random.default_rng(seed)
    kind = kind or str(KINDS[rng.integers(len(KINDS))])
    if frame is None:
        long_side = int(rng.integers(1200, 1601))
        frame = (
            (long_side, long_side * 3 // 4)
            if rng.random() < 0.7
            else (long_side * 3 // 4, long_side)
        )
    width, height = frame
    big = (height * SUPERSAMPLE, width * SUPERSAMPLE)
    geometry = ChartGeometry(gap=rng.uniform(0.1, 0.28), border=rng.uniform(0.2, 0.5))
    colours = chart_colours(rng)
    body = float(rng.uniform(0.01, 0.05))
    quarter_turns = int(rng.integers(4))
    fill = {"small": rng.uniform(0.18, 0.28), "plain": rng.uniform(0.4, 0.8)}.get(
        kind, rng.uniform(0.3, 0.65)
    )
    homography = chart_homography(
        geometry, rng, (big[1], big[0]), fill, quarter_turns, kind == "cut-by-frame"
    )
    centres_big = _apply(homography, geometry.centres())
    pitch_big = _pitch(centres_big)
    canvas = _background(rng, big)
    if kind != "plain":
        _clutter(rng, canvas, pitch_big, int(rng.integers(6, 30)), colours)
    if kind == "white-page":
        page = np.array([rng.uniform(0.25, 0.75) * big[1], rng.uniform(0.25, 0.75) * big[0]])
        size = np.array([rng.uniform(0.5, 0.8) * big[1], rng.uniform(0.6, 1.0) * big[0]])
        _quad(canvas, _random_quad(rng, page, size), rng.uniform(1.3, 2.5))
    if kind == "screen":
        centre = np.array([rng.uniform(0.2, 0.8) * big[1], rng.uniform(0.2, 0.8) * big[0]])
        size = np.array([rng.uniform(0.3, 0.5) * big[1], rng.uniform(0.3, 0.5) * big[0]])
        _quad(canvas, _random_quad(rng, centre, size), rng.uniform(1.0, 3.0, 3))
    exact = kind == "continued-grid" and rng.random() < 0.5
    if kind == "decoy-grid" or (kind == "continued-grid" and not exact):
        _decoy_grid(rng, canvas, homography, geometry, colours, kind == "decoy-grid")
    _place_chart(canvas, homography, _chart_texture(geometry, colours, body))
    if exact:
        _decoy_grid(rng, canvas, homography, geometry, colours, False, exact=True)
    # Heavy blur: a good share of a patch pitch, so that neighbours bleed
    # into every patch's middle.
    pitch = pitch_big / SUPERSAMPLE
    blur = rng.uniform(0.15, 0.4) * pitch if kind == "heavy-blur" else rng.uniform(0.3, 1.6)
    canvas = cv2.GaussianBlur(canvas, (0, 0), blur * SUPERSAMPLE)
    linear = cv2.resize(canvas, (width, height), interpolation=cv2.INTER_AREA)
    # Exposure: the white patch well below clipping, as a careful shot is.
    exposure = rng.uniform(0.45, 0.9)
    linear = _noise(rng, linear * exposure * _lighting(rng, (height, width))[..., None])
    data, suffix = _encode(rng, linear)
    centres = (centres_big + 0.5) / SUPERSAMPLE - 0.5
    outside = bool(((centres < 0) | (centres > np.array([width - 1, height - 1]))).any())
    return ChartPhoto(
        data, suffix, kind, seed, centres, pitch, kind == "heavy-blur" or outside, quarter_turns
    )
