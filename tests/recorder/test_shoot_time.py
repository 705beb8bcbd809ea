"""A sequence shoot of an animated scene exposes each frame's own picture
(frame k compiled at its time, ``recorder.sequence.frame_picture``): the
simulated film's latent images move, an interrupted shoot resumed gives
the frames an uninterrupted one does, and a sequence longer than the
scene's is refused before anything is made.

The shoot runs in this process (:func:`recorder.shoot`), so that the
checkout's own code is what is tested."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import recorder
from portray.errors import PortrayError
from recorder.journal import Journal
from recorder.sim.roll import Roll

SCENE = (
    "sequence frames 3 rate 24\n"
    "Camera at (0, 0, 1000)\nTarget at (0, 0, 0)\n"
    "Light point intensity 1e6 white at (0, 1000, 1000)\n"
    "Object is red sphere at (expr(-300 + 7200 * t), 0, 0) scale (200, 200, 200)\n"
)


def latent_frames(roll: Path) -> list[np.ndarray]:
    """The latent image of each picture's film frame, in picture order."""
    done = Journal.open(roll).done_pictures()
    film = Roll.open(roll / "camera")
    assert film is not None
    return [film.latent(done[picture] - 1).copy() for picture in sorted(done)]


@pytest.fixture
def moving(tmp_path: Path) -> Path:
    path = tmp_path / "moving.scn"
    path.write_text(SCENE)
    return path


def test_each_frame_is_exposed_at_its_own_time_and_a_resume_keeps_it(
    moving: Path, tmp_path: Path
) -> None:
    whole = tmp_path / "whole"
    summary = recorder.shoot([moving], whole, camera_back="16mm", sequence=(1, 3), sim_speed=1e9)
    assert summary["pictures"] == {"0": 1, "1": 2, "2": 3}
    frames = latent_frames(whole)
    for earlier, later in itertools.pairwise(frames):
        assert not np.array_equal(earlier, later), "the sphere moves from frame to frame"

    # Cut short halfway (Ctrl-C in the middle), then resumed.
    cut = tmp_path / "cut"
    exposed: list[int] = []

    def stop_halfway(stage: str, done: int, total: int) -> None:
        if stage.startswith("exposing") and 2 * done >= total and not exposed:
            exposed.append(done)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        recorder.shoot(
            [moving],
            cut,
            camera_back="16mm",
            sequence=(1, 3),
            sim_speed=1e9,
            on_progress=stop_halfway,
        )
    assert 0 < Journal.open(cut).done_count() < 3
    recorder.shoot([moving], cut, resume=True, sim_speed=1e9)
    resumed = latent_frames(cut)
    assert len(resumed) == 3
    for alone, again in zip(frames, resumed, strict=True):
        assert np.array_equal(alone, again)


def test_a_sequence_beyond_the_scenes_frames_is_refused_before_anything_is_made(
    moving: Path, tmp_path: Path
) -> None:
    roll = tmp_path / "roll"
    with pytest.raises(PortrayError, match=r"frame 4: the sequence has frames 1 to 3"):
        recorder.shoot([moving], roll, camera_back="16mm", sequence=(2, 4), sim_speed=1e9)
    assert not (roll / "journal.jsonl").exists() or Journal.open(roll).done_count() == 0
