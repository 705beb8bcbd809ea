"""The film-strip sheet of a developed motion-picture roll: the print cut
into strips laid side by side on a light table, each frame with its
number beside it and the perforations of its gauge (16 mm: one
perforation a frame, on one edge; 35 mm: four a frame, on both edges).
Frames come one at a time and the sheet is written in blocks of strips,
so that its memory does not grow with the roll."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from portray.imageio import ImageStream

FRAMES_PER_STRIP = 12
STRIPS_PER_BLOCK = 8
LIGHT_TABLE = 236  # the light through the perforations and between strips
FILM_EDGE = 18  # the print's edge and frame lines: unexposed negative prints black
NUMBER_INK = 40
GAP = 34  # pixels between strips: room for the frame numbers


@dataclass(frozen=True)
class Gauge:
    """The film's geometry in millimetres: its width, the frame pitch, the
    camera aperture, and the perforations (size along and across the
    film, centre's distance from the edge, how many a frame, both edges)."""

    width: float
    pitch: float
    aperture: tuple[float, float]  # across, along
    perforation: tuple[float, float]  # across, along
    perforation_inset: float
    perforations_per_frame: int
    both_edges: bool
    pixels_per_mm: float


# SMPTE dimensions: 16 mm camera film (1R) pitch 7.62 mm, perforation
# 1.83 x 1.27 mm; 35 mm 4-perf, pitch 4.75 mm a perforation (19 mm a
# frame), perforation 2.79 x 1.98 mm.
GAUGES = {
    16: Gauge(16.0, 7.62, (10.26, 7.49), (1.83, 1.27), 1.8, 1, False, 7.0),
    35: Gauge(35.0, 19.0, (24.89, 18.67), (2.79, 1.98), 3.4, 4, True, 3.0),
}


class StripSheet:
    """A sheet of ``frames`` frames of pictures ``height`` x ``width``
    on ``gauge`` mm film, written to ``stream`` (made with
    :meth:`size`'s width and height) as frames are added in order.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from portray.imageio import image_stream
    >>> sheet = StripSheet(35, 3, 512, 512)
    >>> width, height = sheet.size()
    >>> path = Path(tempfile.mkdtemp()) / "strip.png"
    >>> with image_stream(path, width, height, 3, np.uint8) as stream:
    ...     for number in (1, 2, 3):
    ...         sheet.add(stream, number, np.full((512, 512, 3), 200, np.uint8))
    ...     sheet.finish(stream)
    >>> sheet.picture, (width, height)
    ((56, 56), (173, 228))
    """

    def __init__(self, gauge_mm: int, frames: int, height: int, width: int) -> None:
        self.gauge = GAUGES[gauge_mm]
        self.frames = frames
        g = self.gauge
        self.strip_width = round(g.width * g.pixels_per_mm)
        # A short roll's sheet is only as wide and as tall as its strips.
        self.strips_across = max(1, min(STRIPS_PER_BLOCK, -(-frames // FRAMES_PER_STRIP)))
        frames_down = max(1, min(FRAMES_PER_STRIP, frames))
        self.strip_height = round(frames_down * g.pitch * g.pixels_per_mm)
        # Each strip is cut a millimetre beyond its first and last frames,
        # so that perforations on the frame line stay whole.
        self.margin = round(g.pixels_per_mm)
        box_w, box_h = (round(v * g.pixels_per_mm) for v in g.aperture)
        # The picture fills the aperture's width or height, its aspect kept.
        scale = min(box_w / width, box_h / height)
        self.picture = (max(1, round(height * scale)), max(1, round(width * scale)))
        self.blocks = -(-frames // (FRAMES_PER_STRIP * STRIPS_PER_BLOCK))
        self.block_height = self.strip_height + 2 * self.margin + GAP
        self._pending: list[np.ndarray] = []
        self._numbers: list[int] = []

    def size(self) -> tuple[int, int]:
        """The sheet's width and height in pixels."""
        width = self.strips_across * (self.strip_width + GAP) + GAP
        return width, self.blocks * self.block_height + GAP // 2

    def add(self, stream: ImageStream, number: int, codes: np.ndarray) -> None:
        """Adds the next frame (its number on the roll, from 1, and its
        sRGB codes), writing a block of strips once it is full."""
        import cv2

        resized = cv2.resize(codes, self.picture[::-1], interpolation=cv2.INTER_AREA)
        self._pending.append(np.asarray(resized, dtype=np.uint8))
        self._numbers.append(number)
        if len(self._pending) == FRAMES_PER_STRIP * STRIPS_PER_BLOCK:
            self._write_block(stream)

    def finish(self, stream: ImageStream) -> None:
        """Writes the last, partial block and the bottom margin."""
        if self._pending:
            self._write_block(stream)
        width, _ = self.size()
        stream.write(np.full((GAP // 2, width, 3), LIGHT_TABLE, np.uint8))

    def _write_block(self, stream: ImageStream) -> None:
        import cv2

        width, _ = self.size()
        block = np.full((self.block_height, width, 3), LIGHT_TABLE, np.uint8)
        g = self.gauge
        ppm = g.pixels_per_mm
        for slot, (picture, number) in enumerate(zip(self._pending, self._numbers, strict=True)):
            strip, row = divmod(slot, FRAMES_PER_STRIP)
            left = GAP + strip * (self.strip_width + GAP)
            top = GAP // 2 + self.margin
            if row == 0:
                strip_frames = min(FRAMES_PER_STRIP, len(self._pending) - slot)
                bottom = top + round(strip_frames * g.pitch * ppm) + self.margin
                block[top - self.margin : bottom, left : left + self.strip_width] = FILM_EDGE
            frame_top = top + round(row * g.pitch * ppm)
            # The picture centred across the film and in its pitch.
            y = frame_top + (round(g.pitch * ppm) - picture.shape[0]) // 2
            x = left + (self.strip_width - picture.shape[1]) // 2
            block[y : y + picture.shape[0], x : x + picture.shape[1]] = picture
            self._perforations(block, left, frame_top)
            cv2.putText(
                block,
                str(number),
                (left + self.strip_width + 3, y + picture.shape[0] // 2 + 4),
                cv2.FONT_HERSHEY_PLAIN,
                0.8,
                (NUMBER_INK, NUMBER_INK, NUMBER_INK),
                1,
                cv2.LINE_8,
            )
        stream.write(block)
        self._pending, self._numbers = [], []

    def _perforations(self, block: np.ndarray, left: int, frame_top: int) -> None:
        g = self.gauge
        ppm = g.pixels_per_mm
        across, along = (max(1, round(v * ppm)) for v in g.perforation)
        centres = [g.perforation_inset]
        if g.both_edges:
            centres.append(g.width - g.perforation_inset)
        step = g.pitch / g.perforations_per_frame
        for k in range(g.perforations_per_frame):
            # 16 mm: the perforation sits on the frame line.
            offset = 0.0 if g.perforations_per_frame == 1 else step / 2
            middle = frame_top + round((k * step + offset) * ppm)
            for centre in centres:
                x = left + round(centre * ppm) - across // 2
                y = middle - along // 2
                block[y : y + along, x : x + across] = LIGHT_TABLE
