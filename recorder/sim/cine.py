"""A motion-picture roll developed, printed and projected
(:func:`write_cine_roll_files`): every frame from the first to the last
that saw light goes through the laboratory (``recorder.sim.lab``), then
through the projector's gate, which weaves it a little, into a lossless
video (FFV1 in Matroska, through PyAV) and a film-strip sheet
(``recorder.sim.strip``). Frames stream through one at a time, so that
memory does not grow with the roll; the same roll writes the same bytes.
``docs/film-simulation.md`` ("Motion-picture film") gives the numbers."""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from portray.atomic import AtomicGroup, atomic_group
from recorder.films import FILMS
from recorder.sim import lab
from recorder.sim.roll import Roll
from recorder.sim.strip import StripSheet

VIDEO = "projected.mkv"
STRIP_SHEET = "film-strip.png"
# Gate weave (sideways, slow) and jump (vertical, frame to frame), RMS, as
# shares of the picture's width and height; no published figures were
# found, these are well inside the 1 % of picture width a 16 mm framing
# tolerance (ASA PH22.91 draft) allows.
WEAVE_RMS = 0.001
JUMP_RMS = 0.0005
WEAVE_PERIODS = (40.0, 13.0)  # frames: one 16 mm foot, and a faster part
# FFV1 as archives use it: intra only, version 3, a CRC in every slice.
FFV1_OPTIONS = {"g": "1", "level": "3", "slicecrc": "1", "slices": "4"}


def gate_weave(frame: int, seed: int = 0) -> tuple[float, float]:
    """The projector gate's displacement of frame ``frame`` (from 0) as
    shares of the picture's width and height: a sideways weave, the sum
    of two sines of fixed periods and seeded phases, and a vertical jump,
    seeded by the frame.

    Examples
    --------
    >>> gate_weave(7) == gate_weave(7)
    True
    >>> all(abs(share) < 0.01 for share in gate_weave(7))
    True
    """
    phases = np.random.default_rng([seed, 1]).uniform(0.0, 2 * math.pi, len(WEAVE_PERIODS))
    # Each sine's RMS is 1/sqrt(2): together, RMS 1.
    sines = sum(
        math.sin(2 * math.pi * frame / period + phase)
        for period, phase in zip(WEAVE_PERIODS, phases, strict=True)
    )
    jump = float(np.random.default_rng([seed, 2, frame]).standard_normal())
    return WEAVE_RMS * float(sines), JUMP_RMS * jump


def shifted(image: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """``(height, width, channels)`` moved right by ``dx`` and down by
    ``dy`` pixels, bilinearly; black comes in at the edges (the print's
    frame line).

    Examples
    --------
    >>> ramp = np.arange(4.0).reshape(1, 4, 1)
    >>> shifted(ramp, 0.5, 0.0).ravel().tolist()
    [0.0, 0.5, 1.5, 2.5]
    """
    height, width = image.shape[:2]
    ix, iy = math.floor(dx), math.floor(dy)
    fx, fy = dx - ix, dy - iy
    out = np.zeros_like(image)
    for ox, oy, weight in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)),
                           (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):  # fmt: skip
        if weight == 0:
            continue
        sx, sy = ix + ox, iy + oy
        if abs(sx) >= width or abs(sy) >= height:
            continue
        target = out[max(sy, 0) : height + min(sy, 0), max(sx, 0) : width + min(sx, 0)]
        target += (
            weight * image[max(-sy, 0) : height - max(sy, 0), max(-sx, 0) : width - max(sx, 0)]
        )
    return out


def projected_frames(roll: Roll, seed: int = 0) -> Iterator[tuple[int, np.ndarray]]:
    """Each frame from the first to the last that saw light, as the
    projector shows it: its index and sRGB codes ``(height, width, 3)``.
    A frame that saw no light between them runs through too (it prints
    black).

    Examples
    --------
    >>> roll = Roll(film="V35", length=3, height=4, width=4)
    >>> roll.current = 1
    >>> roll.expose(np.zeros((3, 4, 4)), "R")
    >>> [(index, codes.shape) for index, codes in projected_frames(roll)]
    [(0, (4, 4, 3)), (1, (4, 4, 3))]
    """
    from portray.display import DisplayOptions, load_profile
    from portray.pictures import Picture, device_codes

    srgb = load_profile("srgb")
    options = DisplayOptions()
    for index in range(last_exposed(roll) + 1):
        negative = lab.negative_densities(roll.latent(index), roll.film, index, seed)
        xyz, white = lab.projected_frame(lab.print_densities(negative))
        dx, dy = gate_weave(index, seed)
        xyz = shifted(xyz, dx * roll.width, dy * roll.height)
        yield index, device_codes(Picture(xyz=xyz, white=white), srgb, options)


def last_exposed(roll: Roll) -> int:
    """The index of the roll's last frame that saw light (-1: none did).

    Examples
    --------
    >>> last_exposed(Roll(film="V16", length=3))
    -1
    """
    seen = [i for i, record in enumerate(roll.frames) if record.exposures or record.fogged]
    return seen[-1] if seen else -1


def frame_rate(roll: Roll) -> Fraction:
    """The roll's projection rate as a fraction (23.976 is 24000/1001).

    Examples
    --------
    >>> frame_rate(Roll(film="V16", length=1, fps=24000 / 1001))
    Fraction(24000, 1001)
    """
    return Fraction(roll.fps).limit_denominator(1001)


class _Video:
    """An FFV1 Matroska file written a frame at a time; its flags make the
    muxer and encoder leave out what changes between runs (the segment's
    random UID, the library's version)."""

    def __init__(self, path: Path, width: int, height: int, rate: Fraction) -> None:
        import av

        self.container: Any = av.open(
            str(path), "w", format="matroska", options={"fflags": "+bitexact"}
        )
        self.stream: Any = self.container.add_stream("ffv1", rate=rate, options=FFV1_OPTIONS)
        self.stream.width, self.stream.height, self.stream.pix_fmt = width, height, "bgr0"
        self.stream.codec_context.time_base = 1 / rate
        self.stream.codec_context.thread_count = 1
        self.frames = 0
        self._frame = av.VideoFrame

    def add(self, codes: np.ndarray) -> None:
        frame = self._frame.from_ndarray(np.ascontiguousarray(codes), format="rgb24")
        frame.pts = self.frames
        self.container.mux(self.stream.encode(frame))
        self.frames += 1

    def close(self) -> None:
        self.container.mux(self.stream.encode())
        self.container.close()


def decoded_frames(path: Path) -> Iterator[np.ndarray]:
    """The frames of a video file as RGB codes ``(height, width, 3)``.

    Examples
    --------
    >>> import tempfile
    >>> roll = Roll(film="V16", length=2, height=8, width=8)
    >>> roll.expose(np.ones((3, 8, 8)), "RGB")
    >>> video = write_cine_roll_files(Path(tempfile.mkdtemp()), roll)[0]
    >>> [codes.shape for codes in decoded_frames(video)]
    [(8, 8, 3)]
    """
    import av

    with av.open(str(path)) as container:
        for frame in container.decode(video=0):
            yield frame.to_ndarray(format="rgb24")


def write_cine_roll_files(folder: Path, roll: Roll) -> list[Path]:
    """Develops, prints and projects a motion-picture roll into
    ``folder``: ``projected.mkv`` (FFV1, lossless sRGB at the roll's rate)
    and ``film-strip.png``, written together; returns the files written
    (none when no frame saw light).

    Examples
    --------
    >>> import tempfile
    >>> from recorder.sim import physics
    >>> roll = Roll(film="V16", length=40, height=16, width=16)
    >>> white = physics.reference_exposures("V16") * 10**physics.NEGATIVE_WHITE_LOG_EXPOSURE
    >>> roll.expose(np.broadcast_to(white[:, None, None], (3, 16, 16)), "RGB")
    >>> [p.name for p in write_cine_roll_files(Path(tempfile.mkdtemp()), roll)]
    ['projected.mkv', 'film-strip.png']
    """
    from portray.imageio import image_stream

    count = last_exposed(roll) + 1
    if count == 0:
        return []
    video_path, sheet_path = folder / VIDEO, folder / STRIP_SHEET
    sheet = StripSheet(FILMS[roll.film].gauge_mm, count, roll.height, roll.width)
    width, height = sheet.size()
    with (
        atomic_group() as files,
        files.path(video_path) as staged,
        image_stream(sheet_path, width, height, 3, np.uint8, group=files) as strip,
    ):
        digest = _encode(files, video_path, staged, roll, sheet, strip)
        _check_video(files, video_path, staged, digest, count)
    return [video_path, sheet_path]


def _encode(
    files: AtomicGroup, video_path: Path, staged: Path, roll: Roll, sheet: StripSheet, strip: Any
) -> str:
    """Streams the projected frames into the video and the sheet; the
    digest of every code written."""
    import av

    written = hashlib.sha256()
    try:
        video = _Video(staged, roll.width, roll.height, frame_rate(roll))
        try:
            for index, codes in projected_frames(roll):
                video.add(codes)
                written.update(codes.tobytes())
                sheet.add(strip, index + 1, codes)
        finally:
            video.close()
    except av.FFmpegError as error:
        raise files.failure(video_path, str(error)) from None
    sheet.finish(strip)
    return written.hexdigest()


def _check_video(
    files: AtomicGroup, video_path: Path, staged: Path, digest: str, count: int
) -> None:
    """Reads the staged video back: every frame, the same codes."""
    import av

    read = hashlib.sha256()
    frames = 0
    try:
        for codes in decoded_frames(staged):
            read.update(codes.tobytes())
            frames += 1
    except av.FFmpegError as error:
        raise files.failure(video_path, f"cannot read it back: {error}") from None
    if frames != count or read.hexdigest() != digest:
        raise files.failure(video_path, f"read back {frames} of {count} frames, or other codes")
