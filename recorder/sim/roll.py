"""The film in the simulated camera back: a roll of frames whose latent
images accumulate every exposure, kept in a folder so that it survives
the process (a shoot resumed later finds the same film), then developed
into slides."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from recorder.sim import physics

STATE = "camera.json"


@dataclass
class FrameRecord:
    """What happened to one frame: its exposures in order (R, G, B, N;
    lower case when interrupted) and whether light fogged it."""

    exposures: str = ""
    fogged: bool = False


@dataclass
class Roll:
    """``frames`` frames of ``film``; latent images ``(3, height, width)``."""

    film: str
    length: int
    height: int = 512
    width: int = 512
    current: int = 0  # index of the frame in the gate
    frames: list[FrameRecord] = field(default_factory=list)
    store: Path | None = None

    def __post_init__(self) -> None:
        if not self.frames:
            self.frames = [FrameRecord() for _ in range(self.length)]
        self._latent: dict[int, np.ndarray] = {}

    def latent(self, index: int) -> np.ndarray:
        if index not in self._latent:
            path = self._frame_path(index)
            if path is not None and path.exists():
                with np.load(path) as saved:
                    self._latent[index] = saved["latent"]
            else:
                self._latent[index] = np.zeros((3, self.height, self.width), dtype=np.float32)
        return self._latent[index]

    def _frame_path(self, index: int) -> Path | None:
        return None if self.store is None else self.store / f"frame-{index + 1:03d}.npz"

    def expose(self, exposure: np.ndarray, letter: str) -> None:
        """Adds ``(3, height, width)`` exposure to the frame in the gate."""
        self.latent(self.current)[...] += exposure.astype(np.float32)
        self.frames[self.current].exposures += letter
        self.save_frame(self.current)

    def fog(self) -> None:
        self.latent(self.current)[...] += np.float32(1e4 * physics.REFERENCE_EXPOSURE)
        self.frames[self.current].fogged = True
        self.save_frame(self.current)

    def save_frame(self, index: int) -> None:
        """Writes one frame: its latent image and its record in one file,
        replaced in one step, so that they never disagree after a crash."""
        path = self._frame_path(index)
        if path is None:
            return
        self.store.mkdir(parents=True, exist_ok=True)  # type: ignore[union-attr]
        record = self.frames[index]
        temporary = path.with_suffix(".tmp.npz")
        np.savez(
            temporary,
            latent=self.latent(index),
            exposures=np.array(record.exposures),
            fogged=np.array(record.fogged),
        )
        os.replace(temporary, path)

    def save(self) -> None:
        """Writes the roll's state: film, length, the frame in the gate."""
        if self.store is None:
            return
        self.store.mkdir(parents=True, exist_ok=True)
        state = {
            "film": self.film,
            "length": self.length,
            "height": self.height,
            "width": self.width,
            "current": self.current,
        }
        temporary_state = self.store / (STATE + ".tmp")
        temporary_state.write_text(json.dumps(state, indent=1))
        os.replace(temporary_state, self.store / STATE)

    @classmethod
    def open(cls, store: Path) -> Roll | None:
        """The roll kept in ``store``, if there is one."""
        path = store / STATE
        if not path.exists():
            return None
        state = json.loads(path.read_text())
        frames = []
        for index in range(state["length"]):
            frame_path = store / f"frame-{index + 1:03d}.npz"
            if frame_path.exists():
                with np.load(frame_path) as saved:
                    frames.append(FrameRecord(str(saved["exposures"]), bool(saved["fogged"])))
            else:
                frames.append(FrameRecord())
        return cls(frames=frames, store=store, **state)

    # Development.

    def develop(self, index: int, seed: int = 0) -> np.ndarray:
        """Per-layer diffuse density ``(3, height, width)`` of a frame after
        processing: the characteristic curves of its latent image, with a
        little grain."""
        latent = self.latent(index)
        log_exposure = np.log10(np.maximum(latent, 1e-12) / physics.REFERENCE_EXPOSURE)
        grain = np.random.default_rng([seed, index]).normal(0.0, 0.008, latent.shape)
        densities = np.stack([physics.density_of(log_exposure[layer], layer) for layer in range(3)])
        result: np.ndarray = np.maximum(densities + grain * np.sqrt(densities), 0.0)
        return result


def projected_slide(densities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The slide as projected: XYZ ``(height, width, 3)`` scaled so that the
    clearest possible area (Dmin in every layer) has Y = 1, and that
    area's XYZ, the white the eye adapts to."""
    dye = np.moveaxis(np.maximum(densities - physics.BASE_DENSITY, 0.0), 0, -1)
    xyz = physics.projected_xyz(dye)
    _, curves = physics.characteristic_curves()
    clearest = physics.projected_xyz(np.maximum(curves[:, -1] - physics.BASE_DENSITY, 0.0))
    scale = 1.0 / clearest[1]
    return xyz * scale, clearest * scale
