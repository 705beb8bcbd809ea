"""The calibration report a person reads: a picture (PNG) and a one-page
HTML file beside the profile. Both show every verification patch as the
slide's colour beside what the calibrated profile predicts, with its ΔE00;
bars of the ΔE00 per patch, uncalibrated against calibrated, on an axis;
mean, 95th percentile and max in words; the flagged patches; and a
thumbnail of each photograph with what was found in it drawn on it.

The picture is drawn with OpenCV (no plotting library); the HTML stands
alone: plain CSS, inline SVG bars, thumbnails as ``data:`` URIs.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from calibration.measure import SessionMeasurements
    from calibration.session import FittedSession
    from portray.atomic import AtomicGroup
    from portray.display import DeviceProfile

# What a simulated session and a real one judge the verification against.
SIMULATOR_TRUTH = "the simulator's truth"
MEASUREMENTS = "the photographs' measurements"


@dataclass(frozen=True)
class Thumbnail:
    """A photograph, small, with its registration drawn on it."""

    name: str  # the photograph's file name
    role: str  # what it shows: "the ColorChecker", "target sheet 1", ...
    picture: np.ndarray  # (h, w, 3) uint8 sRGB


@dataclass(frozen=True)
class ReportData:
    """Everything the report shows, per verification patch in order.

    ``target`` and ``result`` are sRGB (uint8): the slide's colour (the
    simulator's truth, or the photographs' measurement) and what the
    calibrated profile predicts for the same codes. ``uncalibrated`` is the
    starting profile's ΔE00 against the same target, when known.
    """

    title: str
    subject: str  # what the verification colours are: "the 24 ColorChecker colours"
    judged_against: str
    names: tuple[str, ...]
    target: np.ndarray
    result: np.ndarray
    calibrated: np.ndarray
    uncalibrated: np.ndarray | None
    flagged: tuple[str, ...] = ()
    thumbnails: tuple[Thumbnail, ...] = ()
    # Further figures in words, e.g. the camera measurement's own share.
    notes: tuple[str, ...] = ()


def in_words(values: np.ndarray) -> str:
    """ΔE00 mean, 95th percentile and max of ``values``, as the report and
    the command line say them.

    Examples
    --------
    >>> import numpy as np
    >>> in_words(np.array([0.5, 1.0, 1.5, 3.0]))
    'ΔE00 mean 1.50, 95th percentile 2.77, max 3.00 (4 patches)'
    """
    return (
        f"ΔE00 mean {values.mean():.2f}, 95th percentile {np.percentile(values, 95):.2f}, "
        f"max {values.max():.2f} ({len(values)} patches)"
    )


def delta_e_text(value: float) -> str:
    """A patch's ΔE00 as written on it.

    Examples
    --------
    >>> delta_e_text(1.234)
    '1.23'
    """
    return f"{value:.2f}"


def html_path(picture: Path) -> Path:
    """The HTML page beside the report picture.

    Examples
    --------
    >>> html_path(Path("out/recorder.png")).as_posix()
    'out/recorder.html'
    """
    return picture.with_suffix(".html")


def summary(data: ReportData) -> tuple[str, ...]:
    """The report's figures in words, a line each."""
    lines = [
        f"Verification: {data.subject}, shot on the slides and never used in the fit, judged "
        f"against {data.judged_against}.",
        f"Calibrated profile: {in_words(data.calibrated)}.",
    ]
    if data.uncalibrated is not None:
        lines.append(f"Uncalibrated (the starting profile): {in_words(data.uncalibrated)}.")
    lines += [f"{note}." for note in data.notes]
    lines.append("A ΔE00 of about 1 is a just-noticeable difference side by side.")
    return tuple(lines)


def flagged_lines(data: ReportData) -> tuple[str, ...]:
    """The flagged patches, a line each (or a line saying there are none)."""
    if not data.flagged:
        return ("None: every patch was even.",)
    return (
        f"{len(data.flagged)} uneven patch(es), measured anyway (dust, glare or blur; drawn "
        "red on the photographs):",
        *data.flagged,
    )


def write_report(picture: Path, data: ReportData, group: AtomicGroup | None = None) -> None:
    """Writes the report picture to ``picture`` and the HTML page beside it
    (:func:`html_path`), both or neither (alone, or as files of ``group``).

    Examples
    --------
    >>> import tempfile
    >>> import numpy as np
    >>> from calibration.report import ReportData, html_path, write_report
    >>> data = ReportData(
    ...     title="example",
    ...     subject="two colours",
    ...     judged_against="the photographs' measurements",
    ...     names=("grey", "red"),
    ...     target=np.array([[128, 128, 128], [200, 40, 30]], np.uint8),
    ...     result=np.array([[130, 127, 126], [196, 44, 33]], np.uint8),
    ...     calibrated=np.array([0.61, 1.48]),
    ...     uncalibrated=np.array([4.2, 9.75]),
    ... )
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     write_report(Path(folder) / "p.png", data)
    ...     page = html_path(Path(folder) / "p.png").read_text(encoding="utf-8")
    >>> "1.48" in page and "mean 1.04" in page
    True
    """
    from calibration.report_html import report_html
    from calibration.report_picture import draw_report
    from portray.atomic import atomic_group
    from portray.imageio import write_image

    with atomic_group(group) as files:
        # The thumbnails make the picture a few hundred kB: zlib's level 6
        # takes a tenth off for 5 ms more than the usual 4 (9: 0.5 s more).
        write_image(picture, draw_report(data), {"png:compressionLevel": 6}, group=files)
        files.write_text(html_path(picture), report_html(data))


def png_data_uri(picture: np.ndarray) -> str:
    """``picture`` (RGB uint8) as a ``data:`` URI of a PNG."""
    import cv2

    ok, encoded = cv2.imencode(".png", np.ascontiguousarray(picture[..., ::-1]))
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 picture
        raise ValueError("cannot encode the thumbnail as PNG")
    return "data:image/png;base64," + base64.b64encode(encoded.tobytes()).decode("ascii")


def escape(text: str) -> str:
    """``text`` for HTML."""
    return html.escape(text, quote=True)


# --- the report's data from a session ------------------------------------


def verification_srgb(
    codes: np.ndarray, profile: DeviceProfile, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The slide's colours (``reference``, XYZ relative to the slide's
    white) and what ``profile`` predicts for the 8-bit ``codes``, as sRGB
    codes, both seen with the profile's white as white."""
    from calibration.session import profile_predicts
    from portray.display import load_profile, xyz_to_device_codes

    srgb = load_profile("srgb")
    predicted, white = profile_predicts(profile, np.asarray(codes))
    shown = xyz_to_device_codes(predicted / white[1], srgb, white / white[1])
    true = xyz_to_device_codes(np.asarray(reference), srgb, white / white[1])
    return true.astype(np.uint8), shown.astype(np.uint8)


def verification_delta_e(profile: DeviceProfile, measured: SessionMeasurements) -> np.ndarray:
    """ΔE00 of what ``profile`` predicts for the verification codes against
    their measured colours, as :func:`calibration.session.fit_session`
    judges the calibrated profile."""
    from calibration.session import delta_e, profile_predicts

    rows = np.array(measured.groups) == "verification"
    shown, shown_white = profile_predicts(profile, measured.codes[rows])
    return delta_e(shown, measured.xyz[rows], shown_white, measured.group_xyz("grid")[-1])


def verification_names(count: int) -> tuple[str, tuple[str, ...]]:
    """What the verification colours are, and their names: the
    ColorChecker's 24, numbered as on the chart (the colours a session
    shoots); any other count is only numbered."""
    from calibration.chart import patch_names

    names = patch_names()
    if count == len(names):
        named = tuple(f"{number} {name}" for number, name in enumerate(names, 1))
        return f"the {count} ColorChecker colours", named
    return f"{count} colours", tuple(f"patch {number}" for number in range(1, count + 1))


def session_report(
    fitted: FittedSession,
    reference: np.ndarray,
    calibrated: np.ndarray,
    uncalibrated: np.ndarray | None,
    judged_against: str,
    encoding: str = "auto",
    notes: tuple[str, ...] = (),
) -> ReportData:
    """The report of a fitted session: ``reference`` the verification
    colours judged against (XYZ relative to the slide's white), the
    photographs (still where the measurements say) read again for the
    thumbnails with ``encoding``."""
    from calibration.report_picture import photo_thumbnails

    measured = fitted.measurements
    rows = np.array(measured.groups) == "verification"
    target, result = verification_srgb(measured.codes[rows], fitted.profile, reference)
    subject, names = verification_names(int(rows.sum()))
    return ReportData(
        title=fitted.profile.name,
        subject=subject,
        judged_against=judged_against,
        names=names,
        target=target,
        result=result,
        calibrated=np.asarray(calibrated, dtype=float),
        uncalibrated=None if uncalibrated is None else np.asarray(uncalibrated, dtype=float),
        flagged=measured.flagged,
        thumbnails=photo_thumbnails(measured, encoding),
        notes=(*notes, f"The camera was characterised on {measured.camera_source}"),
    )
