"""The calibration report's picture, drawn with OpenCV on white: the
figures in words, the verification patches (target beside result, ΔE00 on
each), ΔE00 bars on an axis with a legend, the flagged patches, and the
photographs' thumbnails with their registration drawn on them
(:mod:`calibration.report` writes it)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from calibration.report_data import (
    ReportData,
    Thumbnail,
    bar_axis,
    bar_series,
    dark_text_on,
    delta_e_text,
    flagged_lines,
    patch_legend,
    summary,
)

if TYPE_CHECKING:
    from calibration.geometry import SheetReading
    from calibration.measure import SessionMeasurements

WIDTH = 1280
MARGIN = 40
INNER = WIDTH - 2 * MARGIN
# Hershey simplex: 0.5 gives capitals 14 pixels high, 0.6 gives 16.
SMALL, BODY, HEADING, TITLE = 0.5, 0.6, 0.8, 1.0
LINE = 26  # a line of body text
SMALL_LINE = 22
HEADING_HEIGHT = 48  # a heading, with room above it
TITLE_HEIGHT = 64
# The verification patches: six to a row, as on the ColorChecker.
COLUMNS = 6
CELL_WIDTH = INNER // COLUMNS
SQUARE = 72
CELL_HEIGHT = SQUARE + 6 + SMALL_LINE + 14
# The bars.
AXIS_WIDTH = 64  # tick labels left of the plot
CHART_HEIGHT = 280
LEGEND_HEIGHT = 34
# Thumbnails: five to a row.
THUMB_COLUMNS = 5
THUMB_GAP = 20
THUMB_WIDTH = (INNER - (THUMB_COLUMNS - 1) * THUMB_GAP) // THUMB_COLUMNS
CAPTION_HEIGHT = 4 * SMALL_LINE + 12  # the name, and what it shows in up to three lines
# Flagged patches listed in the picture (the HTML lists them all).
FLAGGED_SHOWN = 12

INK = (30, 30, 30)
RULE = (225, 225, 225)
# Registration drawn on the thumbnails (RGB).
MARKER = (0, 200, 0)
PATCH_BOX = (0, 190, 255)
FLAGGED = (255, 0, 0)
CHART_SQUARE = (255, 230, 0)


@dataclass(frozen=True)
class Layout:
    """Where everything goes: the picture's size and each section's top
    and height, in drawing order."""

    width: int
    height: int
    sections: tuple[tuple[str, int, int], ...]
    summary: tuple[str, ...]  # wrapped lines
    legend: tuple[str, ...]  # the patches' legend, wrapped
    flagged: tuple[str, ...]  # wrapped lines
    label_band: int  # the bars' rotated names
    thumbnail_rows: tuple[int, ...]  # each row's height

    def top(self, section: str) -> int:
        return next(top for name, top, _ in self.sections if name == section)


def _font() -> int:
    import cv2

    font: int = cv2.FONT_HERSHEY_SIMPLEX
    return font


def _thickness(scale: float) -> int:
    return 2 if scale >= HEADING else 1


def _text_width(text: str, scale: float) -> int:
    """The width of ``text`` as :func:`_put_text` draws it (Δ included)."""
    import cv2

    thickness = _thickness(scale)
    width = 0
    for number, part in enumerate(text.split("Δ")):
        if number:
            width += _delta_width(scale)
        if part:
            width += cv2.getTextSize(part, _font(), scale, thickness)[0][0]
    return width


def _cap_height(scale: float) -> int:
    return round(27 * scale)


def _delta_width(scale: float) -> int:
    return round(_cap_height(scale) * 0.8) + 2


def _put_text(
    canvas: np.ndarray,
    text: str,
    origin: tuple[int, int],
    scale: float,
    colour: tuple[int, int, int] = INK,
) -> None:
    """Draws ``text`` with its baseline's left end at ``origin``; Hershey
    fonts have no Δ, so that is drawn as a triangle."""
    import cv2

    thickness = _thickness(scale)
    x, y = origin
    for number, part in enumerate(text.split("Δ")):
        if number:
            cap, side = _cap_height(scale), _delta_width(scale) - 2
            triangle = np.array([[x + 1, y], [x + 1 + side, y], [x + 1 + side // 2, y - cap]])
            cv2.polylines(canvas, [triangle], True, colour, thickness, cv2.LINE_AA)
            x += _delta_width(scale)
        if part:
            cv2.putText(canvas, part, (x, y), _font(), scale, colour, thickness, cv2.LINE_AA)
            x += cv2.getTextSize(part, _font(), scale, thickness)[0][0]


def _wrap(text: str, scale: float, width: int = INNER) -> tuple[str, ...]:
    """``text`` broken into lines no wider than ``width``."""
    lines: list[str] = []
    for word in text.split(" "):
        if lines and _text_width(f"{lines[-1]} {word}", scale) <= width:
            lines[-1] += f" {word}"
        else:
            lines.append(word)
    return tuple(lines)


def _thumbnail_height(thumbnail: Thumbnail) -> int:
    height, width = thumbnail.picture.shape[:2]
    return max(1, round(int(height) * THUMB_WIDTH / int(width)))


def layout(data: ReportData) -> Layout:
    """The picture's layout for ``data``: what :func:`draw_report` draws
    where, and so the picture's size.

    Examples
    --------
    >>> from calibration.report_data import example_data
    >>> data = example_data()
    >>> places = layout(data)
    >>> places.width, [name for name, _, _ in places.sections]
    (1280, ['title', 'summary', 'patches', 'bars', 'flagged'])
    """
    lines = tuple(line for text in summary(data) for line in _wrap(text, BODY))
    legend = _wrap(patch_legend(data), BODY)
    listed = flagged_lines(data)
    if len(data.flagged) > FLAGGED_SHOWN:
        more = len(data.flagged) - FLAGGED_SHOWN
        listed = (
            *listed[: 1 + FLAGGED_SHOWN],
            f"... and {more} more (the HTML page lists them all)",
        )
    flagged = tuple(line for text in listed for line in _wrap(text, BODY))
    label_band = max(_text_width(name, SMALL) for name in data.names) + 12
    rows = [
        data.thumbnails[start : start + THUMB_COLUMNS]
        for start in range(0, len(data.thumbnails), THUMB_COLUMNS)
    ]
    thumbnail_rows = tuple(max(map(_thumbnail_height, row)) + CAPTION_HEIGHT for row in rows)
    patch_rows = -(-len(data.names) // COLUMNS)
    heights = [
        ("title", TITLE_HEIGHT),
        ("summary", LINE * len(lines)),
        ("patches", HEADING_HEIGHT + LINE * len(legend) + 8 + CELL_HEIGHT * patch_rows),
        ("bars", HEADING_HEIGHT + LEGEND_HEIGHT + CHART_HEIGHT + 8 + label_band),
        ("flagged", HEADING_HEIGHT + LINE * len(flagged)),
    ]
    if thumbnail_rows:
        heights.append(("photographs", HEADING_HEIGHT + 8 + sum(thumbnail_rows)))
    sections = []
    top = MARGIN // 2
    for name, height in heights:
        sections.append((name, top, height))
        top += height
    return Layout(
        WIDTH,
        top + MARGIN // 2,
        tuple(sections),
        lines,
        legend,
        flagged,
        label_band,
        thumbnail_rows,
    )


def draw_report(data: ReportData) -> np.ndarray:
    """The report picture, ``(height, width, 3)`` uint8 sRGB, as
    :func:`layout` places it.

    Examples
    --------
    >>> from calibration.report_data import example_data
    >>> data = example_data()
    >>> picture = draw_report(data)
    >>> picture.shape == (layout(data).height, layout(data).width, 3)
    True
    """
    places = layout(data)
    canvas = np.full((places.height, places.width, 3), 255, np.uint8)
    _put_text(
        canvas, f"Calibration report: {data.title}", (MARGIN, places.top("title") + 36), TITLE
    )
    top = places.top("summary")
    for number, line in enumerate(places.summary):
        _put_text(canvas, line, (MARGIN, top + number * LINE + 18), BODY)
    _draw_patches(canvas, data, places)
    _draw_bars(canvas, data, places)
    top = _heading(canvas, "Flagged patches", places.top("flagged"))
    for number, line in enumerate(places.flagged):
        _put_text(canvas, line, (MARGIN, top + number * LINE + 18), BODY)
    if data.thumbnails:
        _draw_thumbnails(canvas, data, places)
    return canvas


def _heading(canvas: np.ndarray, text: str, top: int) -> int:
    """Draws a section heading; returns the top of what follows it."""
    _put_text(canvas, text, (MARGIN, top + 34), HEADING)
    return top + HEADING_HEIGHT


def _draw_patches(canvas: np.ndarray, data: ReportData, places: Layout) -> None:
    import cv2

    top = _heading(canvas, "The verification patches: target beside result", places.top("patches"))
    for number, line in enumerate(places.legend):
        _put_text(canvas, line, (MARGIN, top + number * LINE + 18), BODY)
    top += LINE * len(places.legend) + 8
    for index, name in enumerate(data.names):
        row, column = divmod(index, COLUMNS)
        x, y = MARGIN + column * CELL_WIDTH, top + row * CELL_HEIGHT
        target, result = data.target[index], data.result[index]
        canvas[y : y + SQUARE, x : x + SQUARE] = target
        canvas[y : y + SQUARE, x + SQUARE : x + 2 * SQUARE] = result
        cv2.rectangle(canvas, (x, y), (x + 2 * SQUARE - 1, y + SQUARE - 1), RULE, 1)
        value = delta_e_text(float(data.calibrated[index]))
        width = _text_width(value, BODY)
        _put_text(
            canvas,
            value,
            (x + SQUARE + (SQUARE - width) // 2, y + SQUARE // 2 + 8),
            BODY,
            (0, 0, 0) if dark_text_on(result) else (255, 255, 255),
        )
        _put_text(canvas, name, (x, y + SQUARE + 6 + 16), SMALL)


def _draw_bars(canvas: np.ndarray, data: ReportData, places: Layout) -> None:
    import cv2

    top = _heading(canvas, "ΔE00 per verification patch", places.top("bars"))
    # The legend, at the right.
    series = bar_series(data)
    x = MARGIN + INNER
    for label, _, colour in reversed(series):
        x -= _text_width(label, BODY) + 30
        cv2.rectangle(canvas, (x, top + 4), (x + 18, top + 20), colour, -1)
        _put_text(canvas, label, (x + 26, top + 19), BODY)
        x -= 24
    plot_top = top + LEGEND_HEIGHT
    plot_left, plot_right = MARGIN + AXIS_WIDTH, MARGIN + INNER
    base = plot_top + CHART_HEIGHT
    axis = bar_axis(max(float(np.max(values)) for _, values, _ in series))
    per_unit = CHART_HEIGHT / axis.top
    # The axis: ticks, their values and light rules across.
    for value, label in axis.ticks():
        y = base - round(value * per_unit)
        cv2.line(canvas, (plot_left, y), (plot_right, y), RULE if value else INK, 1)
        cv2.line(canvas, (plot_left - 6, y), (plot_left, y), INK, 1)
        _put_text(canvas, label, (plot_left - 10 - _text_width(label, SMALL), y + 7), SMALL)
    cv2.line(canvas, (plot_left, plot_top), (plot_left, base), INK, 1)
    _put_text(canvas, "ΔE00", (MARGIN, plot_top - 12), SMALL)
    # The bars, a group per patch, and the patches' names turned upright.
    group = (plot_right - plot_left) / len(data.names)
    bar = max(2, int(group * 0.8) // len(series))
    for index, name in enumerate(data.names):
        left = round(plot_left + index * group + (group - bar * len(series)) / 2)
        for number, (_, values, colour) in enumerate(series):
            height = round(float(values[index]) * per_unit)
            x0 = left + number * bar
            if height > 0:
                canvas[base - height : base, x0 : x0 + bar - 1] = colour
        centre = round(plot_left + (index + 0.5) * group)
        _upright_label(canvas, name, centre, base + 8, places.label_band - 8)


def _upright_label(canvas: np.ndarray, text: str, centre: int, top: int, length: int) -> None:
    """``text`` read from bottom to top, ending at ``top``, centred on ``centre``."""
    import cv2

    strip = np.full((SMALL_LINE, length, 3), 255, np.uint8)
    x = length - _text_width(text, SMALL)
    cv2.putText(strip, text, (x, 16), _font(), SMALL, INK, 1, cv2.LINE_AA)
    upright = np.rot90(strip)
    left = centre - SMALL_LINE // 2 - 2
    region = canvas[top : top + length, left : left + SMALL_LINE]
    np.minimum(region, upright, out=region)


def _draw_thumbnails(canvas: np.ndarray, data: ReportData, places: Layout) -> None:
    import cv2

    top = _heading(
        canvas, "The photographs, with what was found in them", places.top("photographs")
    )
    top += 8
    for row, height in enumerate(places.thumbnail_rows):
        for column in range(THUMB_COLUMNS):
            index = row * THUMB_COLUMNS + column
            if index >= len(data.thumbnails):
                break
            thumbnail = data.thumbnails[index]
            picture = thumbnail.picture
            if picture.shape[1] != THUMB_WIDTH:
                picture = cv2.resize(
                    picture,
                    (THUMB_WIDTH, _thumbnail_height(thumbnail)),
                    interpolation=cv2.INTER_AREA,
                )
            x = MARGIN + column * (THUMB_WIDTH + THUMB_GAP)
            canvas[top : top + picture.shape[0], x : x + THUMB_WIDTH] = picture
            below = top + picture.shape[0] + 6
            role = _wrap(thumbnail.role, SMALL, THUMB_WIDTH)
            if len(role) > 3:
                role = (*role[:2], _fit(" ".join(role[2:]), SMALL, THUMB_WIDTH))
            lines = (_fit(f"{index + 1}. {thumbnail.name}", SMALL, THUMB_WIDTH), *role)
            for number, line in enumerate(lines):
                _put_text(canvas, line, (x, below + (number + 1) * SMALL_LINE - 4), SMALL)
        top += height


def _fit(text: str, scale: float, width: int) -> str:
    """``text``, cut short with "..." where it is wider than ``width``."""
    if _text_width(text, scale) <= width:
        return text
    while text and _text_width(text + "...", scale) > width:
        text = text[:-1]
    return text + "..."


# --- thumbnails of the photographs ----------------------------------------


def photo_thumbnails(
    measured: SessionMeasurements, encoding: str = "auto"
) -> tuple[Thumbnail, ...]:
    """Each photograph of the session, read again and made small: the
    ColorChecker with its 24 sampled squares, the blank light box plain,
    and each sheet with its found markers and sampled patch boxes
    (flagged ones red)."""
    from calibration.photos import read_photo

    thumbnails = []
    for index, path in enumerate(measured.photos):
        photo, _ = read_photo(path, encoding)
        picture, scale = _small(photo)
        if index == 0:
            _polygons(picture, np.asarray(measured.chart.squares), scale, CHART_SQUARE)
            role = "the ColorChecker: its 24 sampled squares"
        elif index == 1:
            role = "the blank light box (flat field)"
        else:
            reading = measured.sheets[index - 2]
            role = _draw_sheet(picture, reading, scale)
        if index != 1:
            # Steps of 8 codes: half the bytes, unseen among the patches
            # (the flat light box would show them as rings).
            picture = (picture // 8) * 8 + 4
        thumbnails.append(Thumbnail(path.name, role, picture))
    return tuple(thumbnails)


def _small(photo: np.ndarray) -> tuple[np.ndarray, float]:
    """The photograph ``THUMB_WIDTH`` wide, for the eye (its 99.5th
    percentile white, gamma 2.2, as the markers are looked for), and the
    scale from its pixels."""
    import cv2

    height, width = photo.shape[:2]
    scale = THUMB_WIDTH / width
    size = (THUMB_WIDTH, max(1, round(height * scale)))
    small = cv2.resize(np.asarray(photo, np.float32), size, interpolation=cv2.INTER_AREA)
    top = float(np.percentile(small.mean(axis=2), 99.5))
    shown = np.clip(small / top, 0.0, 1.0) ** (1 / 2.2) if top > 0 else np.zeros_like(small)
    picture = np.round(shown * 255).astype(np.uint8)
    # The camera's noise, which the gamma lifts in the dark, would take
    # most of the report's bytes and shows nothing at this size.
    smooth: np.ndarray = cv2.bilateralFilter(picture, 5, 20, 5)
    return smooth, scale


def _polygons(
    picture: np.ndarray, polygons: np.ndarray, scale: float, colour: tuple[int, int, int]
) -> None:
    """Draws ``polygons`` (photograph pixel-centre coordinates) on the
    thumbnail, whose pixels are 1 / ``scale`` photograph pixels wide,
    smoothly, at a sixteenth of a pixel."""
    import cv2

    shown = (polygons + 0.5) * scale - 0.5
    points = list(np.round(shown * 16).astype(np.int32))
    cv2.polylines(picture, points, True, colour, 1, cv2.LINE_AA, 4)


def _draw_sheet(picture: np.ndarray, reading: SheetReading, scale: float) -> str:
    """Draws a sheet's found markers and sampled boxes; says what it is."""
    import cv2

    from calibration.geometry import SAMPLED_SHARE
    from calibration.layout import REFERENCE

    sheet = reading.sheet
    markers = np.array(
        [m.corners for m in sheet.markers if m.id in reading.markers_found], dtype=np.float64
    )
    if len(markers):
        found = cv2.perspectiveTransform(markers.reshape(1, -1, 2), reading.homography)
        _polygons(picture, found.reshape(-1, 4, 2), scale, MARKER)
    boxes = []
    for patch in sheet.patches:
        half = patch.size * SAMPLED_SHARE / 2
        cx, cy = patch.x + patch.size / 2 - 0.5, patch.y + patch.size / 2 - 0.5
        boxes.append(
            [
                [cx - half, cy - half],
                [cx + half, cy - half],
                [cx + half, cy + half],
                [cx - half, cy + half],
            ]
        )
    mapped = cv2.perspectiveTransform(
        np.array(boxes, np.float64).reshape(1, -1, 2), reading.homography
    )
    # A few pixels wide here: drawn as the upright squares around them,
    # which stay square where a turned outline breaks up.
    shown = (mapped.reshape(-1, 4, 2) + 0.5) * scale - 0.5
    corners = np.round(np.concatenate([shown.min(axis=1), shown.max(axis=1)], axis=1))
    flagged = np.array([p.flagged for p in reading.patches], dtype=bool)
    # Flagged ones last, so that no neighbour's box covers them.
    for boxes, colour in ((corners[~flagged], PATCH_BOX), (corners[flagged], FLAGGED)):
        for x0, y0, x1, y1 in boxes.astype(int):
            cv2.rectangle(picture, (x0, y0), (x1, y1), colour, 1)
    what = "transparency reference" if sheet.patches[0].group == REFERENCE else "target sheet"
    return (
        f"{what} {sheet.index + 1}: {len(reading.markers_found)} of {len(sheet.markers)} markers "
        f"found, {len(sheet.patches)} patches sampled"
    )
