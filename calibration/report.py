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

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from calibration.report_data import (
    MEASUREMENTS,
    SIMULATOR_TRUTH,
    ReportData,
    Thumbnail,
    example_data,
    html_path,
    in_words,
)

if TYPE_CHECKING:
    from calibration.measure import SessionMeasurements
    from calibration.session import FittedSession
    from portray.atomic import AtomicGroup
    from portray.display import DeviceProfile

__all__ = [
    "MEASUREMENTS",
    "SIMULATOR_TRUTH",
    "ReportData",
    "Thumbnail",
    "example_data",
    "html_path",
    "in_words",
    "session_report",
    "verification_delta_e",
    "verification_names",
    "verification_srgb",
    "write_report",
]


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
