"""Shooting slides: a picture in the recorder's channel space onto film,
frame by frame, each frame exposed three times (red, green, blue channels
shown as grey through the matching filters) without advancing.

Safety rests on two records that must agree: the journal (what this job
set out to do and did) and the recorder's status (the frame in the gate
and the exposures it already has). A channel the recorder reports as
exposed on the frame is never exposed again; a frame with an interrupted
exposure, an unexpected one, or light from an opened door is marked
spoiled and the picture is shot again on the next frame.

On an animation camera back the film is a magazine of motion-picture
film and the pictures are a sequence's frames, one after another; the
same three exposures make each frame, and each advance moves the frame
counter by exactly one.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from devices.errors import DeviceError
from devices.film_recorder import (
    ExposureInterrupted,
    FilmSkipped,
    Recorder,
    RecorderError,
    UnexpectedExposure,
)
from devices.framebuffer import CHANNELS, FrameBuffer
from devices.matrix3000.protocol import CHANNEL_LETTERS, STILL_BACK, CameraBack, Flags, Status
from recorder.films import FilmType
from recorder.journal import FORMAT, Journal, spoils

log = logging.getLogger("recorder.shoot")
PictureSource = Callable[[int], np.ndarray]
"""A picture's code values by its number, asked for in the order they are
shot (a sequence's frames, rendered as they are needed)."""


class ShootError(DeviceError):
    """A shoot stopped; the message says why and what to fix before going
    on with --resume."""


class OutOfFilm(ShootError):
    """The roll cannot hold the pictures still to shoot (``missing``);
    resuming would not help."""

    def __init__(self, message: str, missing: list[int]) -> None:
        super().__init__(message)
        self.missing = missing


# More spoiled frames than this in a row, with no picture between, and the
# recorder is failing: going on would only spoil the rest of the roll.
SPOILED_IN_A_ROW = 3


@dataclass
class ShootResult:
    frames: dict[int, int] = field(default_factory=dict)  # picture -> frame
    spoiled: set[int] = field(default_factory=set)


@dataclass
class Shoot:
    """One shoot job on ``film``: ``pictures`` frames showing ``codes``
    (``(512, 512, 3)`` uint8 in the recorder's channel space), or, when
    ``codes`` is ``(n, 512, 512, 3)``, ``pictures / n`` frames of each
    (picture ``i`` shows ``codes[i * n // pictures]``), so that a picture
    shot on many frames is held once; or, when ``codes`` is a
    :data:`PictureSource`, each picture as it asks for it.

    ``back`` is the camera back the recorder must have fitted; on an
    animation back, film is loaded as a magazine of ``magazine`` feet."""

    recorder: Recorder
    framebuffer: FrameBuffer
    journal: Journal
    codes: np.ndarray | PictureSource
    pictures: int
    film: FilmType
    lut: np.ndarray | None = None
    on_exposure: Callable[[], None] = lambda: None
    description: dict[str, Any] = field(default_factory=dict)
    back: CameraBack = STILL_BACK
    magazine: int | None = None
    spoiled_in_a_row: list[int] = field(default_factory=list, init=False)

    def run(self) -> ShootResult:
        codes = self.codes
        if (
            isinstance(codes, np.ndarray)
            and codes.ndim == 4
            and (self.pictures % len(codes) or not len(codes))
        ):
            raise ValueError(f"{len(codes)} pictures given for a shoot of {self.pictures}")
        status = self.recorder.status()
        self._check_back(status)
        self._record_start(status)
        self._check_film_left(status)
        if status.flags & Flags.NO_FILM:
            self._load()
        if status.flags & (Flags.FILTER_JAMMED | Flags.NO_SYNC):
            self.recorder.reset()
        self.recorder.set_crt(128, 200)
        status = self.recorder.status()
        if status.flags & Flags.DOOR_OPEN:
            raise ShootError("the camera door is open: close it")
        if status.flags & Flags.FOGGED and status.frame not in self.journal.spoiled_frames():
            # Light reached the frame in the gate, finished or not.
            self._spoil(status.frame, "the door was opened while it was in the gate")
        elif self.journal.holds_picture(status.frame) and self._pending():
            # Stopped after a picture was finished but before the advance.
            self._advance(status.frame)
        picture = self.journal.next_missing(0)
        while picture is not None:
            self._shoot_picture(picture)
            picture = self.journal.next_missing(picture + 1)
        return ShootResult(self.journal.done_pictures(), self.journal.spoiled_frames())

    def _check_back(self, status: Status) -> None:
        """Refuses, before anything else, a recorder fitted with another
        camera back than the shoot's (a still back's status counts frames
        in 3 digits, an animation back's in 5)."""
        if not self.back.animation and status.digits == self.back.digits:
            return
        fitted = self.recorder.camera_back().back
        if fitted != self.back:
            raise ShootError(
                f"the recorder has the {fitted.description} fitted, not the "
                f"{self.back.description}: fit that back, or shoot with --camera-back "
                f"{fitted.name}"
            )

    def _load(self) -> None:
        if self.back.animation:
            feet = self.magazine or self.back.magazines[0]
            self.recorder.load_magazine(self.film.code, feet)
            frames = self.back.frames(feet)
        else:
            self.recorder.load_film(self.film.code, self.film.frames)
            frames = self.film.frames
        self.journal.add(event="loaded", film=self.film.code, frames=frames)

    def _missing(self) -> list[int]:
        """The pictures not finished, listed (only for a message)."""
        return [p for p in range(self.pictures) if not self.journal.is_done(p)]

    def _record_start(self, status: Status) -> None:
        """A new journal starts from the recorder's state; a resumed one must
        agree with it, and learns the one step a crash may have left out."""
        if self.journal.header() is None:
            self.journal.add(
                event="shoot",
                format=FORMAT,
                pictures=self.pictures,
                film=self.film.code,
                frame=status.frame,
                exposures=status.exposures,
                left=None if status.flags & Flags.NO_FILM else status.left,
                **self.description,
            )
            return
        self.journal.check_recorder(status)
        replay = self.journal.replay
        if replay.position == 0 and not status.flags & Flags.NO_FILM:
            self.journal.add(event="loaded", film=self.film.code, frames=status.left + 1)
        elif replay.advance_pending and status.frame == replay.position + 1:
            self.journal.add(event="advanced", frame=status.frame)

    def _check_film_left(self, status: Status) -> None:
        """Refuses, before anything is exposed, pictures the roll cannot hold."""
        missing = self.pictures - self.journal.done_count()
        if status.flags & Flags.NO_FILM:
            left = (
                self.back.frames(self.magazine or self.back.magazines[0])
                if self.back.animation
                else self.film.frames
            )
        else:
            usable = not (
                status.flags & Flags.FOGGED
                or status.interrupted
                or self.journal.is_spoiled(status.frame)
                or self.journal.holds_picture(status.frame)
                or self.journal.doomed(status.frame)
                or (status.exposures and self.journal.frame_owner(status.frame) is None)
            )
            left = status.left + int(usable)
        if missing > left:
            film = "magazine" if self.back.animation else "roll"
            raise OutOfFilm(
                f"the {film} in the recorder has {left} frame(s) left for {missing} picture(s)",
                self._missing(),
            )

    def _shoot_picture(self, picture: int) -> None:
        while True:
            status = self.recorder.status()
            if status.flags & Flags.DOOR_OPEN:
                raise ShootError(
                    "the camera door is open: the frame in the gate is fogged; close the door "
                    "(the frame will be marked spoiled)"
                )
            frame = status.frame
            owner = self.journal.frame_owner(frame)
            letters = status.exposures
            unexpected = (
                spoils(letters)
                or (letters and owner != picture)
                or self.journal.is_spoiled(frame)
                or self.journal.doomed(frame)
            )
            if unexpected or status.flags & Flags.FOGGED:
                self._spoil(frame, f"exposures {letters or 'none'} on it")
                continue
            if owner != picture:
                self.journal.add(event="begin", picture=picture, frame=frame)
            if self._expose_channels(picture, frame, letters):
                self.recorder.select_filter("blind")
                final = self.recorder.status()
                if final.exposures != "RGB" or final.flags & Flags.FOGGED:
                    self._spoil(frame, f"it holds {final.exposures or 'nothing'}, not R, G, B")
                    continue
                self.journal.add(event="done", picture=picture, frame=frame)
                self.spoiled_in_a_row.clear()
                self._advance(frame, needed=self._pending())
                return

    def _expose_channels(self, picture: int, frame: int, already: str) -> bool:
        for index, channel in enumerate(CHANNELS):
            letter = CHANNEL_LETTERS[channel]
            if letter in already:
                log.info("frame %d: %s already exposed, not again", frame, channel)
                if self.journal.replay.in_flight == letter:
                    # The exposure was made, but the shoot stopped before
                    # the journal said so.
                    self.journal.add(event="exposed", picture=picture, frame=frame, channel=channel)
                continue
            milliseconds = self.film.exposure_ms[channel]
            log.info("frame %d: showing the %s channel as grey", frame, channel)
            self.framebuffer.show_channel_grey(self._picture(picture), index, self.lut)
            self.recorder.select_filter(channel)
            self.recorder.set_exposure(channel, milliseconds)
            self.journal.add(event="exposing", picture=picture, frame=frame, channel=channel)
            try:
                self.recorder.expose(letter, milliseconds / 1000)
            except (ExposureInterrupted, UnexpectedExposure) as error:
                self.journal.add(event="interrupted", picture=picture, frame=frame, channel=channel)
                self.recorder.reset()
                self._spoil(frame, str(error))
                return False
            self.journal.add(event="exposed", picture=picture, frame=frame, channel=channel)
            self.on_exposure()
        return True

    def _picture(self, picture: int) -> np.ndarray:
        codes = self.codes
        if not isinstance(codes, np.ndarray):
            return codes(picture)
        if codes.ndim == 4:
            result: np.ndarray = codes[picture * len(codes) // self.pictures]
            return result
        return codes

    def _spoil(self, frame: int, why: str) -> None:
        if not self.journal.is_spoiled(frame):
            log.warning("frame %d is spoiled (%s); shooting on the next frame", frame, why)
            self.journal.add(event="spoiled", frame=frame, why=why)
        self.spoiled_in_a_row.append(frame)
        self._advance(frame)
        if len(self.spoiled_in_a_row) >= SPOILED_IN_A_ROW:
            frames = ", ".join(map(str, self.spoiled_in_a_row))
            raise ShootError(
                f"{len(self.spoiled_in_a_row)} frames in a row were spoiled ({frames}; the "
                f"last: {why}): the recorder is not exposing reliably; check its video "
                "cable, sync and camera back"
            )

    def _pending(self) -> bool:
        return self.journal.done_count() < self.pictures

    def _advance(self, frame: int, needed: bool = True) -> None:
        try:
            new = self.recorder.advance()
        except FilmSkipped as skipped:
            # The film is where the counter says: the frames passed over are
            # blank, and the next picture goes on the frame in the gate.
            log.warning(
                "the film moved on from frame %d to %d: frames between are left blank",
                frame,
                skipped.frame,
            )
            new = skipped.frame
        except RecorderError as error:
            if error.code == 0x04 and not needed:
                log.info("frame %d was the roll's last; nothing is left to shoot", frame)
                return
            if error.code == 0x04:
                film = "magazine" if self.back.animation else "roll"
                raise OutOfFilm(
                    f"the {film} ran out of film after frame {frame} (spoiled frames used the "
                    "frames to spare)",
                    self._missing(),
                ) from None
            raise
        self.journal.add(event="advanced", frame=new)
