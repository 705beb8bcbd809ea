"""What the calibration report shows, shared by its picture
(:mod:`calibration.report_picture`) and its page
(:mod:`calibration.report_html`): the report's data, its figures in words,
the bars' series and axis. :mod:`calibration.report` writes the two."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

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
