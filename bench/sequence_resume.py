"""How long `portray shoot --resume` of a sequence on the 16 mm back takes
before its first exposure, after 10 frames and after 4,000 (issue 23,
item 4): the journal opened and checked (lines read, seconds), and the
whole resume up to the moment the next frame's picture is asked for
(journal, simulated rig and its camera's roll, the recorder's status
against the journal).

The journals are written entry for entry as a shoot writes them (each
entry checked by the journal's replay as it is added; only the fsync of
each line is left out, to write 36,000 lines in seconds). The simulated
camera is put where such a shoot leaves it: a 400 ft magazine of V16
(16,000 frames) with the frame counter after the last frame shot, every
frame shot with its record in ``camera.json`` and its frame file as the
camera writes it (a 512 x 512 grey ramp exposed R, G, B; the same bytes
in each). ``--roll-open`` times ``Roll.open`` alone on such rolls.

    python bench/sequence_resume.py [--repeat 5] [--roll-open 10,200,4000]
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
from recorder.sim import physics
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
    (folder / "camera").mkdir(parents=True, exist_ok=True)
    (folder / "camera" / "back.json").write_text('{"back": "16mm"}')
    shot_roll(folder / "camera", 16000, done)


def frame_file() -> bytes:
    """A frame file as the simulated camera leaves it: a 512 x 512 grey
    ramp exposed through the red, green and blue filters, then advanced
    past (compressed)."""
    codes = np.broadcast_to(np.arange(512, dtype=np.float64)[None, :, None] / 2, (512, 512, 3))
    with tempfile.TemporaryDirectory() as folder:
        roll = Roll(film="V16", length=1, store=Path(folder))
        for position, channel in ((1, "red"), (2, "green"), (3, "blue")):
            seconds = FILMS["V16"].exposure_ms[channel] / 1000
            roll.expose(physics.film_exposure_of(codes, position, seconds, "V16"), channel[0])
        roll.advance()
        return (Path(folder) / "frame-001.npz").read_bytes()


def shot_roll(store: Path, length: int, done: int) -> int:
    """The roll in ``store`` after ``done`` frames shot R, G, B and
    advanced past: its state and every frame file; the bytes written."""
    roll = Roll(film="V16", length=length, store=store, current=done)
    for record in roll.frames[:done]:
        record.exposures = "RGB"
    roll.save()
    data = frame_file()
    for index in range(done):
        (store / f"frame-{index + 1:03d}.npz").write_bytes(data)
    return done * len(data)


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


def roll_open(frames: int, repeat: int) -> tuple[float, float, int]:
    """The median seconds of ``Roll.open`` on a magazine with ``frames``
    frames shot, wall and CPU (the wall moves with the machine's load),
    and the bytes its frame files take."""
    with tempfile.TemporaryDirectory() as folder:
        store = Path(folder)
        size = shot_roll(store, 16000, frames)
        walls, cpus = [], []
        for _ in range(repeat):
            started, cpu = time.perf_counter(), time.process_time()
            Roll.open(store)
            walls.append(time.perf_counter() - started)
            cpus.append(time.process_time() - cpu)
        return statistics.median(walls), statistics.median(cpus), size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--frames", default="10,4000")
    parser.add_argument("--roll-open", default="10,200,4000")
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
        print("| frame files | Roll.open (ms) | its CPU (ms) | frame files on disk (MiB) |")
        print("| ---: | ---: | ---: | ---: |")
        for frames in map(int, options.roll_open.split(",")):
            wall, cpu, size = roll_open(frames, options.repeat)
            print(f"| {frames:,} | {wall * 1000:.1f} | {cpu * 1000:.1f} | {size / 2**20:,.1f} |")


if __name__ == "__main__":
    main()
