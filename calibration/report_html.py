"""The calibration report as one HTML page that stands alone: plain CSS,
the ΔE00 bars as inline SVG, the thumbnails as ``data:`` URIs; no script,
nothing fetched (:mod:`calibration.report` writes it)."""

from __future__ import annotations

import base64
from html import escape

import numpy as np

from calibration.report_data import (
    ReportData,
    bar_axis,
    bar_series,
    dark_text_on,
    delta_e_text,
    flagged_lines,
    patch_legend,
    summary,
)

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
  color: #1e1e1e; background: #fff; max-width: 1100px; margin: 2em auto; padding: 0 1.5em;
  line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.4em; }
h2 { font-size: 1.2em; margin-top: 1.8em; border-bottom: 1px solid #ddd; }
.summary li { margin: 0.2em 0; }
.patches, .photos { display: flex; flex-wrap: wrap; gap: 16px 14px; }
figure.patch { margin: 0; width: 164px; }
.pair { display: flex; border: 1px solid #ddd; width: 144px; }
.pair span { width: 72px; height: 72px; display: flex; align-items: center;
  justify-content: center; font-weight: 600; }
.patch figcaption { font-size: 0.9em; margin-top: 0.2em; }
svg text { font-family: inherit; }
.photos figure { margin: 0; width: 226px; }
.photos img { max-width: 100%; height: auto; border: 1px solid #ddd; }
.photos figcaption { font-size: 0.9em; }
"""


def _rgb(colour: tuple[int, int, int] | np.ndarray) -> str:
    return "rgb({}, {}, {})".format(*(int(v) for v in colour))


def _png_data_uri(picture: np.ndarray) -> str:
    """``picture`` (RGB uint8) as a ``data:`` URI of a PNG."""
    import cv2

    ok, encoded = cv2.imencode(".png", np.ascontiguousarray(picture[..., ::-1]))
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 picture
        raise ValueError("cannot encode the thumbnail as PNG")
    return "data:image/png;base64," + base64.b64encode(encoded.tobytes()).decode("ascii")


def report_html(data: ReportData) -> str:
    """The report page for ``data``.

    Examples
    --------
    >>> from calibration.report_data import example_data
    >>> data = example_data()
    >>> page = report_html(data)
    >>> page.startswith("<!DOCTYPE html>") and "0.61" in page and "<svg" in page
    True
    """
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f"<title>Calibration report: {escape(data.title)}</title>",
        f"<style>{STYLE}</style>",
        "</head>",
        "<body>",
        f"<h1>Calibration report: {escape(data.title)}</h1>",
        '<ul class="summary">',
        *(f"<li>{escape(line)}</li>" for line in summary(data)),
        "</ul>",
        "<h2>The verification patches: target beside result</h2>",
        f"<p>{escape(patch_legend(data))}</p>",
        '<div class="patches">',
        *_patches(data),
        "</div>",
        "<h2>ΔE00 per verification patch</h2>",
        _bars_svg(data),
        "<h2>Flagged patches</h2>",
        *_flagged(data),
    ]
    if data.thumbnails:
        parts += [
            "<h2>The photographs, with what was found in them</h2>",
            "<p>The ColorChecker's sampled squares in yellow; on each sheet the markers found "
            "in green and every sampled patch box in blue (flagged ones in red).</p>",
            '<div class="photos">',
            *_thumbnails(data),
            "</div>",
        ]
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


def _patches(data: ReportData) -> list[str]:
    cells = []
    for index, name in enumerate(data.names):
        target, result = data.target[index], data.result[index]
        value = delta_e_text(float(data.calibrated[index]))
        ink = "#000" if dark_text_on(result) else "#fff"
        cells.append(
            '<figure class="patch"><div class="pair">'
            f'<span style="background: {_rgb(target)}" title="target"></span>'
            f'<span style="background: {_rgb(result)}; color: {ink}" '
            f'title="result">{value}</span></div>'
            f"<figcaption>{escape(name)}: ΔE00 {value}</figcaption></figure>"
        )
    return cells


def _flagged(data: ReportData) -> list[str]:
    lines = flagged_lines(data)
    if not data.flagged:
        return [f"<p>{escape(lines[0])}</p>"]
    return [
        f"<p>{escape(lines[0])}</p>",
        "<ul>",
        *(f"<li>{escape(line)}</li>" for line in lines[1:]),
        "</ul>",
    ]


def _thumbnails(data: ReportData) -> list[str]:
    return [
        f'<figure><img src="{_png_data_uri(t.picture)}" alt="{escape(t.name)}" '
        f'width="{t.picture.shape[1]}" height="{t.picture.shape[0]}">'
        f"<figcaption>{number}. {escape(t.name)}: {escape(t.role)}</figcaption></figure>"
        for number, t in enumerate(data.thumbnails, 1)
    ]


# The SVG chart's frame (user units).
SVG_WIDTH, SVG_PLOT_HEIGHT = 1050, 300
SVG_LEFT, SVG_TOP, SVG_LABELS = 56, 44, 145


def _bars_svg(data: ReportData) -> str:
    """The ΔE00 bars: an axis with round ticks, a legend, a group of bars
    per patch and its name below, turned."""
    series = bar_series(data)
    axis = bar_axis(max(float(np.max(values)) for _, values, _ in series))
    base = SVG_TOP + SVG_PLOT_HEIGHT
    right = SVG_WIDTH - 10
    height = base + SVG_LABELS

    def y_of(value: float) -> float:
        return base - value / axis.top * SVG_PLOT_HEIGHT

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {SVG_WIDTH} {height}" '
        f'width="100%" role="img" aria-label="ΔE00 per verification patch">',
        f'<text x="{SVG_LEFT - 8}" y="{SVG_TOP - 14}" font-size="14" text-anchor="end">ΔE00</text>',
    ]
    for value, label in axis.ticks():
        y = y_of(value)
        stroke = "#e1e1e1" if value else "#1e1e1e"
        out.append(
            f'<line x1="{SVG_LEFT - 6}" y1="{y:.1f}" x2="{right}" y2="{y:.1f}" stroke="{stroke}"/>'
        )
        out.append(
            f'<text x="{SVG_LEFT - 10}" y="{y + 5:.1f}" font-size="14" '
            f'text-anchor="end">{label}</text>'
        )
    out.append(
        f'<line x1="{SVG_LEFT}" y1="{SVG_TOP}" x2="{SVG_LEFT}" y2="{base}" stroke="#1e1e1e"/>'
    )
    # The legend, top right.
    x = right
    for label, _, colour in reversed(series):
        x -= 8 * len(label) + 34
        out.append(
            f'<rect x="{x}" y="4" width="16" height="16" fill="{_rgb(colour)}"/>'
            f'<text x="{x + 22}" y="18" font-size="14">{escape(label)}</text>'
        )
    group = (right - SVG_LEFT) / len(data.names)
    bar = group * 0.8 / len(series)
    for index, name in enumerate(data.names):
        left = SVG_LEFT + index * group + (group - bar * len(series)) / 2
        for number, (label, values, colour) in enumerate(series):
            value = float(values[index])
            y = y_of(value)
            out.append(
                f'<rect x="{left + number * bar:.1f}" y="{y:.1f}" width="{bar - 1:.1f}" '
                f'height="{base - y:.1f}" fill="{_rgb(colour)}">'
                f"<title>{escape(name)}, {escape(label)}: {delta_e_text(value)}</title></rect>"
            )
        centre = SVG_LEFT + (index + 0.5) * group
        out.append(
            f'<text transform="translate({centre + 5:.1f} {base + 8}) rotate(-90)" '
            f'font-size="13" text-anchor="end">{escape(name)}</text>'
        )
    out.append("</svg>")
    return "\n".join(out)
