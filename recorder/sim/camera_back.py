"""The simulated recorder's camera back: the film physics behind the
Matrix 3000 protocol simulator (``devices.sim.matrix3000``). Each shot is
the CRT's light through the filter (``recorder.sim.physics``) added to
the latent image of the frame in the gate, on a roll of film kept in a
folder (``recorder.sim.roll``) so that a shoot resumed in another process
finds the same film: the frame counter is the roll's frame in the gate, a
magazine's length its frames, and which back it was loaded on is kept
beside it (``back.json``), so that film is never found on another back."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from devices.film_recorder import FilmBack, Gate, Shot
from devices.framebuffer import VideoSource
from devices.matrix3000 import protocol
from devices.sim.faults import Faults
from devices.sim.matrix3000 import CameraFaults, Matrix3000Simulator, SimClock
from portray.atomic import WriteError, write_bytes_atomically
from recorder.films import FILMS
from recorder.sim import physics
from recorder.sim.roll import FilmStoreError, Roll

BACK_STATE = "back.json"


class CameraBack(FilmBack):
    """The film in the camera back ``back`` (the still back's Kodachrome,
    or an animation back's magazine): the roll in ``store`` (when there is
    one there) or none loaded; without ``store`` the film lives in memory.
    A store holding film of another back is refused (:class:`FilmStoreError`)."""

    def __init__(
        self, store: Path | None = None, back: protocol.CameraBack = protocol.STILL_BACK
    ) -> None:
        self.store = store
        self.back = back
        self.roll: Roll | None = None
        if store is not None:
            self.roll = Roll.open(store)
            if self.roll is not None:
                _check_back(store, back)

    def knows(self, film: str) -> bool:
        return film in FILMS

    def load(self, film: str, frames: int) -> None:
        self.roll = Roll(film=film, length=frames, store=self.store)
        if self.store is not None:
            # The back first: a crash between the two leaves a back with no
            # film, never film without its back.
            state = json.dumps({"back": self.back.name}).encode("utf-8")
            try:
                self.store.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise FilmStoreError(
                    f"{self.store}: cannot make the folder: {error.strerror}"
                ) from None
            try:
                write_bytes_atomically(self.store / BACK_STATE, state)
            except WriteError as error:
                raise FilmStoreError(str(error)) from None
        self.roll.save()

    def gate(self) -> Gate | None:
        roll = self.roll
        if roll is None:
            return None
        frame = roll.frames[roll.current]
        return Gate(roll.film, roll.current + 1, roll.length, frame.exposures, frame.fogged)

    def _loaded(self) -> Roll:
        if self.roll is None:
            raise RuntimeError("the simulator acted on film with none loaded")
        return self.roll

    def expose(self, shot: Shot) -> None:
        roll = self._loaded()
        exposure = physics.film_exposure_of(
            shot.video, shot.position, shot.seconds, roll.film, shot.brightness, shot.contrast
        )
        roll.expose(exposure * shot.share, shot.letter)

    def fog(self) -> None:
        self._loaded().fog()

    def advance(self) -> None:
        self._loaded().advance()


def _check_back(store: Path, back: protocol.CameraBack) -> None:
    """Film kept in ``store`` was loaded on ``back`` (film without a
    ``back.json`` is the still back's, kept before there were others)."""
    path = store / BACK_STATE
    try:
        kept = json.loads(path.read_text(encoding="utf-8"))["back"] if path.exists() else "still"
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as error:
        raise FilmStoreError(f"{path}: cannot read the camera back: {error}") from None
    if kept != back.name:
        other = protocol.BACKS.get(kept)
        held = other.description if other is not None else repr(kept)
        raise FilmStoreError(
            f"{store}: this film was loaded on the {held}, not the {back.description}: fit that "
            f"back (--camera-back {kept}) or keep the other back's film in another folder"
        )


class SimulatedRecorder(Matrix3000Simulator):
    """The simulated Matrix 3000 with its film physics: the protocol
    simulator on a :class:`CameraBack` keeping its film in ``store``, fitted
    with the camera back ``back``. ``roll`` is the film loaded (``None``:
    none)."""

    def __init__(
        self,
        send: Callable[[bytes], None],
        video: VideoSource | None,
        *,
        store: Path | None = None,
        clock: SimClock | None = None,
        faults: Faults | None = None,
        camera_faults: CameraFaults | None = None,
        back: protocol.CameraBack = protocol.STILL_BACK,
    ) -> None:
        self.camera_back = CameraBack(store, back)
        super().__init__(send, video, self.camera_back, clock, faults, camera_faults, back=back)

    @property
    def roll(self) -> Roll | None:
        return self.camera_back.roll
