"""The simulated camera's roll kept in a folder (recorder/sim/roll.py):
opening it reads the same files after 3 frames as after 40, the frame
in the gate's record coming from its own file; the frames keep their
latent images exactly."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from recorder.sim.roll import STATE, Roll

_opened: list[list[str]] = []


def _audit(event: str, args: tuple[object, ...]) -> None:
    if event == "open" and _opened and isinstance(args[0], str | Path):
        _opened[-1].append(str(args[0]))


sys.addaudithook(_audit)  # every file Python opens, counted while a test asks


@contextmanager
def files_opened() -> Iterator[list[str]]:
    _opened.append([])
    try:
        yield _opened[-1]
    finally:
        _opened.pop()


def shot(store: Path, frames: int) -> Roll:
    """A roll in ``store`` with ``frames`` frames exposed R, G, B and
    advanced past, as the simulated camera back shoots them, and a
    fourth exposure (red) on the frame in the gate."""
    roll = Roll(film="V16", length=100, height=8, width=8, store=store)
    roll.save()
    for frame in range(frames):
        for number, letter in enumerate("RGB"):
            roll.expose(np.full((3, 8, 8), frame + number / 4), letter)
        roll.advance()
    roll.expose(np.ones((3, 8, 8)), "r")
    return roll


def test_opening_reads_the_same_files_however_many_frames_were_shot(tmp_path: Path) -> None:
    opened = []
    for frames in (3, 40):
        store = tmp_path / str(frames)
        shot(store, frames)
        with files_opened() as files:
            roll = Roll.open(store)
        assert roll is not None and roll.current == frames
        assert [record.exposures for record in roll.frames[: frames + 2]] == (
            ["RGB"] * frames + ["r", ""]
        )
        kept = [Path(name) for name in files if Path(name).is_relative_to(store)]
        opened.append(sorted(path.relative_to(store).as_posix() for path in kept))
    assert opened[0] == [STATE, "frame-004.npz"], opened[0]
    assert opened[1] == [STATE, "frame-041.npz"], opened[1]


def test_frames_that_left_the_gate_keep_their_latent_images(tmp_path: Path) -> None:
    """Compressed once they left the gate, the same latent images."""
    shot(tmp_path, 5)
    gate = (tmp_path / "frame-006.npz").stat().st_size
    assert all((tmp_path / f"frame-00{n}.npz").stat().st_size < gate / 2 for n in range(1, 6))
    roll = Roll.open(tmp_path)
    assert roll is not None
    for frame in range(5):
        expected = np.float32(frame) + np.float32(frame + 0.25) + np.float32(frame + 0.5)
        assert np.array_equal(roll.latent(frame), np.full((3, 8, 8), expected, np.float32))
    assert np.array_equal(roll.latent(5), np.ones((3, 8, 8), np.float32))


def test_a_crash_before_the_advance_is_saved_keeps_the_gate_frames_record(
    tmp_path: Path,
) -> None:
    """The exposure is in its frame file, the state file still has the
    records of the last advance: the frame file wins."""
    roll = shot(tmp_path, 2)
    roll.expose(np.ones((3, 8, 8)), "G")
    reopened = Roll.open(tmp_path)
    assert reopened is not None and reopened.frames[2].exposures == "rG"


def test_a_roll_kept_before_the_state_held_the_records(tmp_path: Path) -> None:
    shot(tmp_path, 3)
    state = json.loads((tmp_path / STATE).read_text())
    del state["records"]
    (tmp_path / STATE).write_text(json.dumps(state))
    roll = Roll.open(tmp_path)
    assert roll is not None
    assert [record.exposures for record in roll.frames[:5]] == ["RGB"] * 3 + ["r", ""]
