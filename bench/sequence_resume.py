"""How long `portray shoot --resume` of a sequence on the 16 mm back takes
before its first exposure, after 10 frames and after 4,000 (issue 23,
item 4): the journal opened and checked (lines read, seconds), and the
whole resume up to the moment the next frame's picture is asked for
(journal, simulated rig, the recorder's status against the journal).

The journals are written entry for entry as a shoot writes them (each
entry checked by the journal's replay as it is added; only the fsync of
each line is left out, to write 36,000 lines in seconds). The simulated
camera is put where such a shoot leaves it: a 400 ft magazine of V16 (16,000 frames)
with the frame counter after the last frame shot. Its frame files are
not written (4,000 latent images are 12 GB); ``--roll-open`` times
``Roll.open`` separately with real frame files, which it reads one by
one.

    python bench/sequence_resume.py [--repeat 5] [--roll-open 10,200]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from devices.matrix3000.protocol import BACKS
from recorder.exposure import Shoot
from recorder.films import FILMS
from recorder.journal import FORMAT, Journal
from recorder.rig import StoppableClock, simulated_rig
from recorder.sim.roll import Roll


class FirstPicture(Exception):
    """Raised when the resumed shoot asks for its first picture."""


def write_journal(folder: Path, done: int) -> None:
    real_fsync = os.fsync
    os.fsync = lambda descriptor: None  # type: ignore[assignment]
    try:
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
            framebuffer="comtal",
            profile=None,
            camera_back="16mm",
            magazine=400,
            sequence=[1, done + 1],
        )
        journal.add(event="loaded", film="V16", frames=16000)
        for picture in range(done):
            frame = picture + 1
            journal.add(event="begin", picture=picture, frame=frame)
            for channel in ("red", "green", "blue"):
                journal.add(event="exposing", picture=picture, frame=frame, channel=channel)
                journal.add(event="exposed", picture=picture, frame=frame, channel=channel)
            journal.add(event="done", picture=picture, frame=frame)
            journal.add(event="advanced", frame=frame + 1)
    finally:
        os.fsync = real_fsync
    roll = Roll(film="V16", length=16000, store=folder / "camera", current=done)
    (folder / "camera").mkdir(parents=True, exist_ok=True)
    (folder / "camera" / "back.json").write_text('{"back": "16mm"}')
    roll.save()


def resume_until_first_picture(folder: Path) -> tuple[float, float, int]:
    """Seconds to open the journal, seconds to the first picture asked
    for, and the lines the journal read."""

    def picture(number: int) -> np.ndarray:
        raise FirstPicture

    started = time.perf_counter()
    journal = Journal.open(folder)
    opened = time.perf_counter() - started
    try:
        with simulated_rig(folder, camera_back="16mm", clock=StoppableClock(1e9)) as rig:
            Shoot(
                rig.recorder,
                rig.framebuffer,
                journal,
                picture,
                journal.header()["pictures"],  # type: ignore[index]
                FILMS["V16"],
                back=BACKS["16mm"],
                magazine=400,
            ).run()
    except FirstPicture:
        pass
    return opened, time.perf_counter() - started, journal.read


def roll_open(frames: int, repeat: int) -> float:
    with tempfile.TemporaryDirectory() as folder:
        store = Path(folder)
        roll = Roll(film="V16", length=4000, store=store, current=frames)
        roll.save()
        for index in range(frames):
            roll.frames[index].exposures = "RGB"
            roll.latent(index)[...] = 1.0
            roll.save_frame(index)
        times = []
        for _ in range(repeat):
            started = time.perf_counter()
            Roll.open(store)
            times.append(time.perf_counter() - started)
        return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--frames", default="10,4000")
    parser.add_argument("--roll-open", default="10,200")
    options = parser.parse_args()
    print(
        "| frames done | journal lines | lines read | open journal (ms) | to first picture (ms) |"
    )
    print("| ---: | ---: | ---: | ---: | ---: |")
    for done in map(int, options.frames.split(",")):
        with tempfile.TemporaryDirectory() as name:
            folder = Path(name)
            write_journal(folder, done)
            lines = (folder / "journal.jsonl").read_bytes().count(b"\n")
            runs = [resume_until_first_picture(folder) for _ in range(options.repeat)]
            opened = statistics.median(run[0] for run in runs) * 1000
            first = statistics.median(run[1] for run in runs) * 1000
            print(f"| {done:,} | {lines:,} | {runs[0][2]:,} | {opened:.1f} | {first:.0f} |")
    if options.roll_open:
        print()
        print("| frame files | Roll.open (ms) |")
        print("| ---: | ---: |")
        for frames in map(int, options.roll_open.split(",")):
            print(f"| {frames:,} | {roll_open(frames, options.repeat) * 1000:.0f} |")


if __name__ == "__main__":
    main()
