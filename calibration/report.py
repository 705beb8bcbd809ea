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
    """A photograph, small, with its registration drawn on it.

    Attributes
    ----------
    name
        The photograph's file name.
    role
        What it shows and what was found in it ("target sheet 1: 4 of 4
        markers found, 459 patches sampled").
    picture
        ``(h, w, 3)`` uint8, for the eye.
    """

    name: str
    role: str
    picture: np.ndarray


@dataclass(frozen=True)
class ReportData:
    """Everything the report shows; the arrays are per verification patch,
    in order.

    Attributes
    ----------
    title
        The profile's name.
    subject
        What the verification colours are ("the 24 ColorChecker colours").
    judged_against
        What the ΔE00 are measured from: :data:`SIMULATOR_TRUTH` or
        :data:`MEASUREMENTS`.
    names
        Each patch's name ("1 dark skin").
    target, result
        ``(n, 3)`` uint8 sRGB: the slide's colour (the simulator's truth, or
        the photographs' measurement) and what the calibrated profile
        predicts for the same codes.
    calibrated, uncalibrated
        ``(n,)`` ΔE00 of the calibrated profile and of the starting one
        (None where unknown) against the target.
    flagged
        The uneven patches measured anyway, as the measurement names them.
    thumbnails
        A thumbnail per photograph, in order.
    notes
        Further figures in words, a sentence each (no full stop).
    """

    title: str
    subject: str
    judged_against: str
    names: tuple[str, ...]
    target: np.ndarray
    result: np.ndarray
    calibrated: np.ndarray
    uncalibrated: np.ndarray | None
    flagged: tuple[str, ...] = ()
    thumbnails: tuple[Thumbnail, ...] = ()
    notes: tuple[str, ...] = ()


def example_data(
    calibrated: tuple[float, ...] = (0.61,),
    uncalibrated: tuple[float, ...] | None = None,
    flagged: tuple[str, ...] = (),
) -> ReportData:
    """A small report's data, for examples: a patch per calibrated ΔE00
    (grey, red, green, blue, ...), each result a code or two off its target.

    >>> example_data((0.5, 1.5)).names
    ('grey', 'red')
    """
    names = ("grey", "red", "green", "blue")
    colours = np.array([[128, 128, 128], [200, 40, 30], [40, 160, 60], [40, 60, 200]])
    count = len(calibrated)
    target = colours[np.arange(count) % len(colours)]
    return ReportData(
        title="example",
        subject=f"{count} colour(s)",
        judged_against=MEASUREMENTS,
        names=tuple(names[index % len(names)] for index in range(count)),
        target=target.astype(np.uint8),
        result=np.clip(target + np.array([2, -1, -2]), 0, 255).astype(np.uint8),
        calibrated=np.array(calibrated, dtype=float),
        uncalibrated=None if uncalibrated is None else np.array(uncalibrated, dtype=float),
        flagged=flagged,
    )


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


# The bars' colours (sRGB).
UNCALIBRATED = (214, 110, 90)
CALIBRATED = (40, 100, 190)


def bar_series(data: ReportData) -> list[tuple[str, np.ndarray, tuple[int, int, int]]]:
    """The bars per patch, left to right: label, ΔE00 and colour of each.

    Examples
    --------
    >>> data = example_data((0.5,), uncalibrated=(6.0,))
    >>> [label for label, _, _ in bar_series(data)]
    ['uncalibrated (the starting profile)', 'calibrated']
    """
    series = [("calibrated", data.calibrated, CALIBRATED)]
    if data.uncalibrated is not None:
        series.insert(0, ("uncalibrated (the starting profile)", data.uncalibrated, UNCALIBRATED))
    return series


@dataclass(frozen=True)
class Axis:
    """A ΔE00 axis from 0 to ``top`` in round steps, labelled with
    ``digits`` decimals."""

    step: float
    top: float
    digits: int

    def ticks(self) -> list[tuple[float, str]]:
        """Each tick's value and label, from 0 up."""
        count = round(self.top / self.step)
        return [(n * self.step, f"{n * self.step:.{self.digits}f}") for n in range(count + 1)]


def bar_axis(highest: float) -> Axis:
    """The axis for bars up to ``highest``: at most eight steps of 1, 2 or
    5 times a power of ten, the first that reaches it.

    Examples
    --------
    >>> bar_axis(18.7)
    Axis(step=5.0, top=20.0, digits=0)
    >>> [label for _, label in bar_axis(2.07).ticks()]
    ['0.0', '0.5', '1.0', '1.5', '2.0', '2.5']
    """
    power = 10.0 ** np.floor(np.log10(max(highest, 1e-9) / 8))
    step = next(f * power for f in (1, 2, 5, 10) if highest / (f * power) <= 8)
    steps = max(1, int(np.ceil(highest / step - 1e-9)))
    digits = 0 if step >= 1 else int(np.ceil(-np.log10(step) - 1e-9))
    return Axis(float(step), float(step * steps), digits)


def dark_text_on(colour: np.ndarray) -> bool:
    """Whether black text reads better than white on ``colour`` (sRGB codes).

    Examples
    --------
    >>> dark_text_on(np.array([250, 220, 40])), dark_text_on(np.array([40, 30, 90]))
    (True, False)
    """
    luma = 0.2126 * colour[0] + 0.7152 * colour[1] + 0.0722 * colour[2]
    return bool(luma > 140)


def patch_legend(data: ReportData) -> str:
    """What the verification patches' pairs show, in words."""
    return (
        f"Each pair: left, the slide's colour ({data.judged_against}); right, what the "
        "calibrated profile predicts for the same codes; on it, their ΔE00."
    )


def summary(data: ReportData) -> tuple[str, ...]:
    """The report's figures in words, a sentence each.

    Examples
    --------
    >>> data = example_data((0.5, 1.5))
    >>> summary(data)[1]
    'Calibrated profile: ΔE00 mean 1.00, 95th percentile 1.45, max 1.50 (2 patches).'
    """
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
    """What the report says of the flagged patches: a heading line, then a
    line each (or one line saying there are none).

    Examples
    --------
    >>> data = example_data((0.5,), flagged=("03-sheet-1.tif: patch (40, 60) of set grid",))
    >>> flagged_lines(data)[1]
    '03-sheet-1.tif: patch (40, 60) of set grid'
    """
    if not data.flagged:
        return ("None: every patch was even.",)
    return (
        f"{len(data.flagged)} uneven patch(es), measured anyway (dust, glare or blur; drawn "
        "red on the photographs):",
        *data.flagged,
    )


def write_report(picture: Path, data: ReportData, group: AtomicGroup | None = None) -> None:
    """Writes the report: the picture and the HTML page beside it, both or
    neither.

    Parameters
    ----------
    picture
        The picture's name (its extension picks the format; PNG as a rule);
        the page is :func:`html_path` of it.
    data
        What the report shows.
    group
        The atomic group the two files join (:func:`portray.atomic.atomic_group`),
        to land with the profile; alone without.

    Examples
    --------
    >>> import tempfile
    >>> from calibration.report import html_path, write_report
    >>> data = example_data((0.61, 1.48), uncalibrated=(4.2, 9.75))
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


# --- the report's data from a session ------------------------------------


def verification_srgb(
    codes: np.ndarray, profile: DeviceProfile, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The slide's colours and what ``profile`` predicts for the same
    codes, as sRGB, both seen with the profile's white as white.

    Parameters
    ----------
    codes
        ``(n, 3)`` 8-bit code values of the verification patches.
    profile
        The calibrated profile.
    reference
        ``(n, 3)`` XYZ of the slide's colours, relative to the slide's
        white (Y = 1).

    Returns
    -------
    target, result
        ``(n, 3)`` uint8 sRGB codes.

    Examples
    --------
    A colour exactly as the profile predicts it shows the same twice:

    >>> import numpy as np
    >>> from calibration.session import profile_predicts
    >>> from portray.display import load_profile
    >>> profile = load_profile("film-recorder")
    >>> codes = np.array([[255, 255, 255], [200, 40, 30]])
    >>> xyz, white = profile_predicts(profile, codes)
    >>> target, result = verification_srgb(codes, profile, xyz / white[1])
    >>> np.array_equal(target, result), target[0].tolist()
    (True, [255, 255, 255])
    """
    from calibration.session import profile_predicts
    from portray.display import load_profile, xyz_to_device_codes

    srgb = load_profile("srgb")
    predicted, white = profile_predicts(profile, np.asarray(codes))
    shown = xyz_to_device_codes(predicted / white[1], srgb, white / white[1])
    true = xyz_to_device_codes(np.asarray(reference), srgb, white / white[1])
    return true.astype(np.uint8), shown.astype(np.uint8)


def verification_delta_e(profile: DeviceProfile, measured: SessionMeasurements) -> np.ndarray:
    """ΔE00 of what ``profile`` predicts for a session's verification codes
    against their measured colours, each relative to its white, as
    :func:`calibration.session.fit_session` judges the calibrated profile:
    for a real session's uncalibrated figures, with the starting profile.

    Parameters
    ----------
    profile
        The profile judged.
    measured
        The session's measurements (:func:`calibration.measure.measure_photos`).

    Returns
    -------
    numpy.ndarray
        ``(n,)`` ΔE00 per verification patch, in order
        (``tests/calibration/test_report.py`` runs it on a simulated session).
    """
    from calibration.session import delta_e, profile_predicts

    rows = np.array(measured.groups) == "verification"
    shown, shown_white = profile_predicts(profile, measured.codes[rows])
    return delta_e(shown, measured.xyz[rows], shown_white, measured.group_xyz("grid")[-1])


def verification_names(count: int) -> tuple[str, tuple[str, ...]]:
    """What the verification colours are, and their names: the
    ColorChecker's 24, numbered as on the chart (the colours a session
    shoots); any other count is only numbered.

    Examples
    --------
    >>> subject, names = verification_names(24)
    >>> subject, names[0], names[-1]
    ('the 24 ColorChecker colours', '1 dark skin', '24 black 2')
    >>> verification_names(2)
    ('2 colours', ('patch 1', 'patch 2'))
    """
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
    """The report's data for a fitted session.

    Parameters
    ----------
    fitted
        The fit and its measurements; the photographs must still be where
        the measurements say: they are read again for the thumbnails.
    reference
        ``(n, 3)`` XYZ of the verification colours judged against, relative
        to the slide's white.
    calibrated, uncalibrated
        ``(n,)`` ΔE00 of the calibrated profile and of the starting one
        (None where unknown) against ``reference``.
    judged_against
        :data:`SIMULATOR_TRUTH` or :data:`MEASUREMENTS`.
    encoding
        How the photographs are encoded (:func:`calibration.photos.read_photo`).
    notes
        Further figures in words; the camera model's source is added.

    Returns
    -------
    ReportData
        For :func:`write_report` (``tests/calibration/test_report.py`` runs
        it on a simulated session).
    """
    from calibration.report_picture import photo_thumbnails

    measured = fitted.measurements
    rows = np.array(measured.groups) == "verification"
    target, result = verification_srgb(measured.codes[rows], fitted.profile, reference)
    subject, names = verification_names(int(rows.sum()))
    tone: tuple[str, ...] = ()
    if measured.tone is not None:
        tone = (
            "The 8-bit photographs' tone curve, estimated from the chart's grey row: "
            f"{measured.tone.describe()} (the greys met to {measured.tone.residual:.2f} codes rms)",
        )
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
        notes=(*notes, f"The camera was characterised on {measured.camera_source}", *tone),
    )
