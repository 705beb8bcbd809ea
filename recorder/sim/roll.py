"""The film in the simulated camera back: a roll of frames whose latent
images accumulate every exposure, kept in a folder so that it survives
the process (a shoot resumed later finds the same film: ``camera.json``,
the roll's state with every frame's record, and a file a frame with
its latent image and record, compressed once the frame has left the
gate), then developed into slides
(:func:`write_roll_files`)."""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from portray.atomic import WriteError, write_bytes_atomically
from portray.errors import PortrayError
from recorder.films import FILMS
from recorder.sim import physics

STATE = "camera.json"


class FilmStoreError(PortrayError):
    """The simulated camera's film cannot be kept in its folder (a full
    disk, a file-size limit, a read-only folder) or read back from it (a
    damaged file); the message names the file."""


@dataclass
class FrameRecord:
    """What happened to one frame: its exposures in order (R, G, B, N;
    lower case when interrupted) and whether light fogged it."""

    exposures: str = ""
    fogged: bool = False


@dataclass
class Roll:
    """``frames`` frames of ``film``; latent images ``(3, height, width)``;
    ``fps``: the rate a motion-picture roll is projected at."""

    film: str
    length: int
    height: int = 512
    width: int = 512
    current: int = 0  # index of the frame in the gate
    frames: list[FrameRecord] = field(default_factory=list)
    store: Path | None = None
    fps: float = 24.0

    def __post_init__(self) -> None:
        if not self.frames:
            self.frames = [FrameRecord() for _ in range(self.length)]
        self._latent: dict[int, np.ndarray] = {}

    def latent(self, index: int) -> np.ndarray:
        """A frame's latent image. A roll kept in a folder holds one frame in
        memory (each change to a frame is saved at once), so that a shoot's
        memory does not grow with the roll's length."""
        if index not in self._latent:
            path = self._frame_path(index)
            if path is not None:
                self._latent.clear()
            if path is not None and path.exists():
                self._latent[index] = _saved_frame(path)["latent"]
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

    def save_frame(self, index: int, compressed: bool = False) -> None:
        """Writes one frame: its latent image and its record in one file,
        replaced in one step, so that they never disagree after a crash;
        ``compressed`` for a frame that has left the gate."""
        path = self._frame_path(index)
        if path is None:
            return
        record = self.frames[index]
        data = io.BytesIO()
        save = np.savez_compressed if compressed else np.savez
        save(
            data,
            latent=self.latent(index),
            exposures=np.array(record.exposures),
            fogged=np.array(record.fogged),
        )
        self._keep(path, data.getvalue())

    def advance(self) -> None:
        """Moves the next frame into the gate. The frame leaving it is kept
        compressed from now on: its latent image, the sum of a few exposures
        of 8-bit codes, has few distinct values, so a 512 x 512 frame's
        3 MiB keep in 20 to 100 KiB, losslessly (a 400 ft magazine: about
        1.5 GB, not 48 GiB). The frame in the gate stays uncompressed, each
        exposure rewriting it at a third of the cost."""
        record = self.frames[self.current] if self.current < self.length else None
        if record is not None and (record.exposures or record.fogged):
            self.save_frame(self.current, compressed=True)
        self.current += 1
        self.save()

    def save(self) -> None:
        """Writes the roll's state: film, length, the frame in the gate."""
        if self.store is None:
            return
        state = {
            "film": self.film,
            "length": self.length,
            "height": self.height,
            "width": self.width,
            "current": self.current,
        }
        if FILMS[self.film].motion_picture:  # a still roll's state stays as it was
            state["fps"] = self.fps
        state["records"] = _runs(self.frames)
        self._keep(self.store / STATE, json.dumps(state, indent=1).encode("utf-8"))

    def _keep(self, path: Path, data: bytes) -> None:
        """Writes one of the roll's files through portray's writer."""
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise FilmStoreError(
                f"{path.parent}: cannot make the folder: {error.strerror}"
            ) from None
        try:
            write_bytes_atomically(path, data)
        except WriteError as error:
            raise FilmStoreError(str(error)) from None

    @classmethod
    def open(cls, store: Path) -> Roll | None:
        """The roll kept in ``store``, if there is one. Its state file holds
        every frame's record as of the last advance, so that opening reads
        two files however many frames were shot: that one, and the record
        (not the latent image) of the frame in the gate, which each
        exposure saves in its own file."""
        path = store / STATE
        if not path.exists():
            return None
        try:
            state = json.loads(path.read_text(encoding="utf-8"))
            length, current = int(state["length"]), int(state.get("current", 0))
            runs = state.pop("records", None)
            frames = None if runs is None else _records(runs, length)
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as error:
            raise FilmStoreError(f"{path}: cannot read the camera's state: {error}") from None
        if frames is None:  # kept before the state held the records: every frame's own
            frames = [_saved_record(store, index) or FrameRecord() for index in range(length)]
        elif 0 <= current < length:
            frames[current] = _saved_record(store, current) or FrameRecord()
        try:
            return cls(frames=frames, store=store, **state)
        except TypeError as error:
            raise FilmStoreError(f"{path}: cannot read the camera's state: {error}") from None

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


def _saved_frame(path: Path, names: tuple[str, ...] = ("latent",)) -> dict[str, Any]:
    """Arrays ``names`` of a frame file (each read only when named), or a
    clear error naming a damaged file."""
    try:
        with np.load(path) as saved:
            return {name: saved[name] for name in names}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:
        raise FilmStoreError(f"{path}: cannot read the frame: {error}") from None


def _saved_record(store: Path, index: int) -> FrameRecord | None:
    """The record saved with frame ``index`` of the roll in ``store``
    (``None``: the frame has no file), without reading its latent image."""
    path = store / f"frame-{index + 1:03d}.npz"
    if not path.exists():
        return None
    saved = _saved_frame(path, ("exposures", "fogged"))
    return FrameRecord(str(saved["exposures"]), bool(saved["fogged"]))


def _runs(frames: list[FrameRecord]) -> list[list[Any]]:
    """The frames' records as runs ``[count, exposures, fogged]``: a
    sequence's thousands of frames exposed alike are one run, so that the
    state file stays small however far the roll is shot.

    Examples
    --------
    >>> _runs([FrameRecord("RGB"), FrameRecord("RGB"), FrameRecord(), FrameRecord()])
    [[2, 'RGB', False], [2, '', False]]
    """
    runs: list[list[Any]] = []
    for record in frames:
        if runs and (runs[-1][1], runs[-1][2]) == (record.exposures, record.fogged):
            runs[-1][0] += 1
        else:
            runs.append([1, record.exposures, record.fogged])
    return runs


def _records(runs: Any, length: int) -> list[FrameRecord]:
    """The frames' records from their runs (:func:`_runs`), checked to
    cover the roll's ``length`` frames (``ValueError``, ``TypeError``:
    they do not).

    Examples
    --------
    >>> [record.exposures for record in _records([[2, "RGB", False], [1, "", False]], 3)]
    ['RGB', 'RGB', '']
    """
    frames = [
        FrameRecord(str(exposures), bool(fogged))
        for count, exposures, fogged in runs
        for _ in range(int(count))
    ]
    if len(frames) != length:
        raise ValueError(f"records of {len(frames)} frames for a roll of {length}")
    return frames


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


def write_roll_files(folder: Path, roll: Roll) -> list[Path]:
    """Develops every frame of a simulated roll that saw light into
    ``folder``: per frame an XYZ ``.exr`` and an sRGB ``.png`` of the
    projected slide, and a contact sheet of the roll; returns the files
    written."""
    # Imported on use: the camera simulator needs the roll, not the writers.
    from portray.display import DisplayOptions, load_profile
    from portray.imageio import write_image
    from portray.pictures import Picture, device_codes, write_picture

    srgb = load_profile("srgb")
    written: list[Path] = []
    thumbnails = []
    for index, record in enumerate(roll.frames):
        if not record.exposures and not record.fogged:
            continue
        xyz, white = projected_slide(roll.develop(index))
        picture = Picture(xyz=xyz, white=white)
        stem = folder / f"frame-{index + 1:03d}"
        written += write_picture(stem.with_suffix(".exr"), picture, srgb, explicit_display=False)
        written += write_picture(stem.with_suffix(".png"), picture, srgb, explicit_display=True)
        codes = device_codes(picture, srgb, DisplayOptions())
        thumbnails.append(codes[::4, ::4])
    if thumbnails:
        columns = min(6, len(thumbnails))
        rows = -(-len(thumbnails) // columns)
        tile = thumbnails[0].shape
        sheet = np.full(
            (rows * (tile[0] + 4) + 4, columns * (tile[1] + 4) + 4, 3), 24, dtype=np.uint8
        )
        for number, thumbnail in enumerate(thumbnails):
            row, column = divmod(number, columns)
            top, left = 4 + row * (tile[0] + 4), 4 + column * (tile[1] + 4)
            sheet[top : top + tile[0], left : left + tile[1]] = thumbnail
        path = folder / "contact-sheet.png"
        write_image(path, sheet)
        written.append(path)
    return written
