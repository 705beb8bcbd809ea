"""The simulated recorder's camera back: the film physics behind the
Matrix 3000 protocol simulator (``devices.sim.matrix3000``). Each shot is
the CRT's light through the filter (``recorder.sim.physics``) added to
the latent image of the frame in the gate, on a roll of film kept in a
folder (``recorder.sim.roll``) so that a shoot resumed in another process
finds the same film."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from devices.film_recorder import FilmBack, Gate, Shot
from devices.framebuffer import VideoSource
from devices.sim.faults import Faults
from devices.sim.matrix3000 import CameraFaults, Matrix3000Simulator, SimClock
from recorder.films import FILMS
from recorder.sim import physics
from recorder.sim.roll import Roll


class CameraBack(FilmBack):
    """Kodachrome in the camera back: the roll in ``store`` (when there is
    one there) or none loaded; without ``store`` the film lives in memory."""

    def __init__(self, store: Path | None = None) -> None:
        self.store = store
        self.roll: Roll | None = Roll.open(store) if store is not None else None

    def knows(self, film: str) -> bool:
        return film in FILMS

    def load(self, film: str, frames: int) -> None:
        self.roll = Roll(film=film, length=frames, store=self.store)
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
        exposure = physics.exposure_of(
            shot.video, shot.position, shot.seconds, shot.brightness, shot.contrast
        )
        self._loaded().expose(exposure * shot.share, shot.letter)

    def fog(self) -> None:
        self._loaded().fog()

    def advance(self) -> None:
        roll = self._loaded()
        roll.current += 1
        roll.save()


class SimulatedRecorder(Matrix3000Simulator):
    """The simulated Matrix 3000 with its film physics: the protocol
    simulator on a :class:`CameraBack` keeping its film in ``store``.
    ``roll`` is the film loaded (``None``: none)."""

    def __init__(
        self,
        send: Callable[[bytes], None],
        video: VideoSource | None,
        *,
        store: Path | None = None,
        clock: SimClock | None = None,
        faults: Faults | None = None,
        camera_faults: CameraFaults | None = None,
    ) -> None:
        self.camera_back = CameraBack(store)
        super().__init__(send, video, self.camera_back, clock, faults, camera_faults)

    @property
    def roll(self) -> Roll | None:
        return self.camera_back.roll
