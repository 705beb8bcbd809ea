"""A sequence shot on an animation camera back, frame after frame of
motion-picture film: each picture exposed through the three filters on
its own frame and the film advanced exactly one frame; the film transport's
faults; a recorder with another back refused; the journal's checkpoints,
so that a resume reads the same few lines after ten frames or four
thousand; and a journal that disagrees with the recorder's frame counter
never believed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from devices.matrix3000.protocol import BACKS, STILL_BACK
from devices.sim.matrix3000 import CameraFaults
from recorder.exposure import OutOfFilm, Shoot, ShootError
from recorder.films import FILMS
from recorder.journal import CHECKPOINT_FRAMES, FORMAT, Journal, JournalError
from recorder.rig import simulated_rig
from recorder.sim.roll import Roll

V16 = FILMS["V16"]
BACK = BACKS["16mm"]


class Pictures:
    """A picture per number, each a different grey, and the order asked."""

    def __init__(self) -> None:
        self.asked: list[int] = []

    def __call__(self, picture: int) -> np.ndarray:
        self.asked.append(picture)
        return np.full((512, 512, 3), 40 + 7 * picture % 200, dtype=np.uint8)


def shoot(
    roll: Path, pictures: int, faults: CameraFaults | None = None, **options: object
) -> tuple[Pictures, Journal]:
    source = Pictures()
    journal = Journal.open(roll)
    with simulated_rig(roll, camera_faults=faults, camera_back="16mm") as rig:
        Shoot(
            rig.recorder,
            rig.framebuffer,
            journal,
            source,
            pictures,
            V16,
            back=BACK,
            magazine=100,
            **options,  # type: ignore[arg-type]
        ).run()
    return source, journal


def film(roll: Path) -> Roll:
    opened = Roll.open(roll / "camera")
    assert opened is not None
    return opened


def check_sequence(roll: Path, pictures: int) -> dict[int, int]:
    """Every picture once, in order on increasing frames, each frame of
    one exposed R, G, B once; every exposed frame a picture's or spoiled."""
    journal = Journal.open(roll)
    done = journal.done_pictures()
    assert sorted(done) == list(range(pictures))
    frames = [done[p] for p in range(pictures)]
    assert frames == sorted(set(frames)), frames
    spoiled = journal.spoiled_frames()
    records = film(roll).frames
    for frame in frames:
        assert records[frame - 1].exposures == "RGB" and not records[frame - 1].fogged
    for number, record in enumerate(records, 1):
        if record.exposures:
            assert number in spoiled or number in frames, (number, record)
    return done


def test_a_sequence_is_shot_frame_after_frame_on_the_16mm_back(tmp_path: Path) -> None:
    source, journal = shoot(tmp_path, 5)
    assert check_sequence(tmp_path, 5) == {p: p + 1 for p in range(5)}
    assert source.asked[::3] == [0, 1, 2, 3, 4] and len(source.asked) == 15
    roll = film(tmp_path)
    assert (roll.film, roll.length, roll.current) == ("V16", 4000, 5)
    assert journal.header() is not None and journal.header()["format"] == FORMAT  # type: ignore[index]
    assert journal.replay.film_end == 4000


def test_the_film_transport_s_faults_leave_every_picture_once(tmp_path: Path) -> None:
    """A claw that slips is advanced again; a double pull-down leaves a
    blank frame and the next picture goes on the frame after it."""
    # Drawn per command from the simulator's seeded generator.
    faults = CameraFaults(slip=0.3, double=0.3)
    shoot(tmp_path, 12, faults)
    done = check_sequence(tmp_path, 12)
    frames = [done[p] for p in range(12)]
    assert frames[-1] > 12, "a double pull-down left a blank frame"
    blank = set(range(1, frames[-1] + 1)) - set(frames)
    assert all(not film(tmp_path).frames[f - 1].exposures for f in blank)


def test_a_recorder_with_another_back_is_refused(tmp_path: Path) -> None:
    with (
        simulated_rig(tmp_path / "a", camera_back="16mm") as rig,
        pytest.raises(ShootError, match="the recorder has the 16 mm animation back fitted, not"),
    ):
        Shoot(rig.recorder, rig.framebuffer, Journal.open(tmp_path / "a"), Pictures(), 2, V16).run()
    with (
        simulated_rig(tmp_path / "b", camera_back="35mm") as rig,
        pytest.raises(ShootError, match="--camera-back 35mm"),
    ):
        Shoot(
            rig.recorder,
            rig.framebuffer,
            Journal.open(tmp_path / "b"),
            Pictures(),
            2,
            V16,
            back=BACK,
        ).run()
    assert not (tmp_path / "a" / "journal.jsonl").exists()
    assert STILL_BACK.films == ("K25",)


def test_film_of_one_back_is_not_found_on_another(tmp_path: Path) -> None:
    from recorder.sim.roll import FilmStoreError

    shoot(tmp_path, 1)
    with (
        pytest.raises(FilmStoreError, match="loaded on the 16 mm animation back, not the 35 mm"),
        simulated_rig(tmp_path, camera_back="35mm"),
    ):
        pass


def test_a_sequence_longer_than_the_magazine_left_is_refused_before_any_exposure(
    tmp_path: Path,
) -> None:
    journal = Journal.open(tmp_path)
    with simulated_rig(tmp_path, camera_back="16mm") as rig:
        with pytest.raises(OutOfFilm, match="the magazine in the recorder has 4000 frame"):
            Shoot(rig.recorder, rig.framebuffer, journal, Pictures(), 4001, V16, back=BACK).run()
        assert rig.camera is not None and rig.camera.roll is None, "nothing loaded"


# The journal of a long sequence.


@pytest.fixture(autouse=True)
def no_fsync(monkeypatch: pytest.MonkeyPatch) -> None:
    """Journals of thousands of frames written in seconds: each line is
    still written and flushed, only not waited for on the disk."""
    import os

    monkeypatch.setattr(os, "fsync", lambda descriptor: None)


def write_journal(folder: Path, done: int) -> Journal:
    """The journal a sequence of ``done + 1`` frames on the 16 mm back
    writes when it stops after ``done`` frames, entry for entry (each
    checked by the journal's replay as it is added)."""
    journal = Journal.open(folder)
    journal.add(
        event="shoot",
        format=FORMAT,
        pictures=done + 1,
        film="V16",
        frame=0,
        exposures="",
        left=None,
        scenes=["anim.scn"],
        camera_back="16mm",
        magazine=100,
        sequence=[1, done + 1],
    )
    journal.add(event="loaded", film="V16", frames=4000)
    for picture in range(done):
        frame = picture + 1
        journal.add(event="begin", picture=picture, frame=frame)
        for channel in ("red", "green", "blue"):
            journal.add(event="exposing", picture=picture, frame=frame, channel=channel)
            journal.add(event="exposed", picture=picture, frame=frame, channel=channel)
        journal.add(event="done", picture=picture, frame=frame)
        journal.add(event="advanced", frame=frame + 1)
    return journal


def test_a_resume_reads_the_same_few_lines_after_10_frames_or_4000(tmp_path: Path) -> None:
    reads = {}
    for done in (10, 130, 4000):
        folder = tmp_path / str(done)
        written = write_journal(folder, done)
        journal = Journal.open(folder)
        assert journal.done_count() == done and journal.replay.position == done + 1
        assert journal.done_pictures() == written.done_pictures()
        assert journal.frames_left() == 4000 - done
        assert journal.next_missing(0) == done and journal.lines == written.lines
        reads[done] = journal.read
    # Ten frames: read whole (no checkpoint yet); after that never more
    # than two checkpoints' worth of frames, however many were shot.
    assert reads[10] == 2 + 9 * 10
    bound = 2 * (CHECKPOINT_FRAMES + 1) * 9 + 3
    assert reads[130] <= bound and reads[4000] <= bound, reads
    text = (tmp_path / "4000" / "journal.jsonl").read_text()
    assert text.count('"event": "checkpoint"') == 4001 // CHECKPOINT_FRAMES


def test_a_resumed_long_sequence_goes_on_where_it_stopped(tmp_path: Path) -> None:
    """130 frames journalled and on the film (the film's record made to
    match), then the rest of the sequence shot by a resume."""
    write_journal(tmp_path, 130)
    with simulated_rig(tmp_path, camera_back="16mm") as rig:
        assert rig.camera is not None
        rig.camera.load("V16", 4000)
        roll = rig.camera.roll
        assert roll is not None
        for record in roll.frames[:130]:
            record.exposures = "RGB"
        roll.current = 130
        roll.save()
    source = Pictures()
    journal = Journal.open(tmp_path)
    with simulated_rig(tmp_path, camera_back="16mm") as rig:
        Shoot(
            rig.recorder, rig.framebuffer, journal, source, 131, V16, back=BACK, magazine=100
        ).run()
    assert source.asked == [130] * 3
    assert journal.done_pictures()[130] == 131


def test_a_journal_that_disagrees_with_the_frame_counter_is_refused(tmp_path: Path) -> None:
    shoot(tmp_path, 3)
    roll = film(tmp_path)
    roll.current += 2  # the film moved by hand
    roll.save()
    with pytest.raises(JournalError, match="the journal has frame 4 in the gate, the recorder 6"):
        shoot(tmp_path, 4)
    assert film(tmp_path).current == 5


def test_a_checkpoint_that_is_not_what_the_lines_before_say_is_refused(tmp_path: Path) -> None:
    import json

    from recorder.journal import CHAIN_START, chained

    write_journal(tmp_path, 200)
    path = tmp_path / "journal.jsonl"
    lines = path.read_text().splitlines()
    last = max(i for i, line in enumerate(lines) if '"checkpoint"' in line)
    entry = json.loads(lines[last])
    entry["done"] = [[0, 1, entry["done"][0][2] - 1]]
    lines[last] = json.dumps(entry)
    # Digests computed again over the edit, as someone who knew the format would.
    digest, out = CHAIN_START, []
    for line in lines:
        item = json.loads(line)
        item.pop("digest")
        digest = chained(digest, item)
        out.append(json.dumps({**item, "digest": digest}))
    path.write_text("".join(line + "\n" for line in out))
    with pytest.raises(JournalError, match="not what the lines before it say"):
        Journal.open(tmp_path)
