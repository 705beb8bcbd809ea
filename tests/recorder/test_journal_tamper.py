"""A journal edited after it was written is never believed: seeded random
tamperings of real journals (a field changed, lines removed, repeated,
moved or blanked, frames swapped, the file cut at any byte, the digests
stripped or computed again over the edit) either resume to a correct roll
(only what a crash could leave: a cut end the recorder agrees with) or
are refused with one line before anything is exposed. Never are two
pictures on one frame."""

from __future__ import annotations

import contextlib
import json
import random
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from devices.errors import DeviceError
from devices.sim.matrix3000 import CameraFaults
from recorder.exposure import OutOfFilm, Shoot
from recorder.films import FILMS
from recorder.journal import CHAIN_START, NAME, Journal, JournalError, chained
from recorder.rig import simulated_rig
from recorder.sim.roll import Roll

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"
# Two pictures that differ, so that a picture on the wrong frame would show.
TWO_FAST_FRAMES = ("--sim-speed", "1e9", "--frames", "2")
CODES = np.stack([np.full((512, 512, 3), value, dtype=np.uint8) for value in (90, 200)])


def shoot(roll: Path, pictures: int, **options: Any) -> None:
    """``pictures`` frames (the first half showing one picture, the rest
    the other) with the journal in ``roll``; ``stop_after`` exposures,
    the process is interrupted; ``faults``, the camera has them."""
    stop_after = options.get("stop_after")
    count = [0]

    def exposed() -> None:
        count[0] += 1
        if count[0] == stop_after:
            raise KeyboardInterrupt

    codes = CODES if pictures % 2 == 0 else CODES[:1]
    with simulated_rig(roll, camera_faults=options.get("faults")) as rig:
        Shoot(
            rig.recorder,
            rig.framebuffer,
            Journal.open(roll),
            codes,
            pictures,
            FILMS["K25"],
            on_exposure=exposed,
        ).run()


def camera_state(roll: Path) -> tuple[int, list[tuple[str, bool]]]:
    film = Roll.open(roll / "camera")
    assert film is not None
    return film.current, [(frame.exposures, frame.fogged) for frame in film.frames]


def check_roll(roll: Path, pictures: int) -> None:
    """Every picture exactly once on a clean frame holding R, G, B once
    each, each frame at most one picture, every exposed frame a picture's
    or marked spoiled."""
    journal = Journal.open(roll)
    done = journal.done_pictures()
    assert sorted(done) == list(range(pictures)), done
    assert len(set(done.values())) == pictures, f"two pictures on one frame: {done}"
    spoiled = journal.spoiled_frames()
    _, frames = camera_state(roll)
    for frame in done.values():
        assert frames[frame - 1] == ("RGB", False) and frame not in spoiled, (frame, frames)
    for number, (exposures, _) in enumerate(frames, 1):
        letters = exposures.upper()
        assert len(set(letters)) == len(letters), f"frame {number} exposed twice: {exposures}"
        if exposures:
            assert number in spoiled or number in done.values(), (number, exposures)


@dataclass(frozen=True)
class Base:
    """A real roll folder: a journal and the simulated film it describes."""

    name: str
    folder: Path
    pictures: int


@pytest.fixture(scope="module")
def bases(tmp_path_factory: pytest.TempPathFactory) -> list[Base]:
    made = []
    for name, pictures, options, then_finish in (
        ("finished", 2, {}, False),
        ("stopped after 2 exposures", 2, {"stop_after": 2}, False),
        ("stopped after 4 exposures", 3, {"stop_after": 4}, False),
        ("stopped after 6 exposures", 2, {"stop_after": 6}, False),
        # The door opened at the 14th command: a spoiled frame, then resumed.
        ("a spoiled frame", 2, {"faults": CameraFaults(at={14: "door"})}, True),
    ):
        folder = tmp_path_factory.mktemp("base") / "roll"
        # Stopped by Ctrl-C, or by the open door.
        with contextlib.suppress(KeyboardInterrupt, DeviceError):
            shoot(folder, pictures, **options)
        if then_finish:
            shoot(folder, pictures)
        made.append(Base(name, folder, pictures))
    assert Journal.open(made[-1].folder).spoiled_frames(), "the door spoiled a frame"
    return made


# Tamperings. Each takes the journal's lines (without newlines) and a
# generator and returns the new file's text and whether it must be refused.

Lines = list[str]
Tamper = Callable[[Lines, random.Random], tuple[str, bool]]


def _text(lines: Lines) -> str:
    return "".join(line + "\n" for line in lines)


def _changed_value(value: Any, chooser: random.Random) -> Any:
    if isinstance(value, bool) or value is None:
        return chooser.choice([0, 1, "x"])
    if isinstance(value, int):
        return value + chooser.choice([-2, -1, 1, 2, 7])
    if isinstance(value, str):
        options = ["red", "green", "blue", "done", "exposed", "begin", "advanced", "", "RGB"]
        return chooser.choice([option for option in options if option != value])
    return [value]


def change_field(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    index = chooser.randrange(len(lines))
    entry = json.loads(lines[index])
    key = chooser.choice([key for key in entry if key != "digest"])
    entry[key] = _changed_value(entry[key], chooser)
    lines = [*lines[:index], json.dumps(entry), *lines[index + 1 :]]
    return _text(lines), True


def delete_inside(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    start = chooser.randrange(len(lines) - 1)
    stop = chooser.randint(start + 1, len(lines) - 1)
    return _text(lines[:start] + lines[stop:]), True


def duplicate(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    index = chooser.randrange(len(lines))
    return _text([*lines[: index + 1], lines[index], *lines[index + 1 :]]), True


def reorder(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    first, second = chooser.sample(range(len(lines)), 2)
    lines = list(lines)
    lines[first], lines[second] = lines[second], lines[first]
    return _text(lines), True


def swap_frames(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    """The frames of two finished pictures swapped, or one moved."""
    entries = [json.loads(line) for line in lines]
    done = [i for i, entry in enumerate(entries) if entry.get("event") in ("done", "begin")]
    if len(done) < 2:
        return change_field(lines, chooser)
    first, second = chooser.sample(done, 2)
    if entries[first]["frame"] == entries[second]["frame"]:
        entries[first]["frame"] += 1
    else:
        entries[first]["frame"], entries[second]["frame"] = (
            entries[second]["frame"],
            entries[first]["frame"],
        )
    return _text([json.dumps(entry) for entry in entries]), True


def cut_at_a_byte(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    text = _text(lines)
    return text[: chooser.randrange(len(lines[0]) + 1, len(text))], False


def keep_a_prefix(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    return _text(lines[: chooser.randrange(1, len(lines))]), False


def strip_digests(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    entries = [json.loads(line) for line in lines]
    for entry in entries:
        entry.pop("digest")
    return _text([json.dumps(entry) for entry in entries]), True


def damage_a_line(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
    index = chooser.randrange(len(lines))
    junk = chooser.choice(["", "not json", "[1, 2]", '{"event": "done"}', lines[index][:-3]])
    return _text([*lines[:index], junk, *lines[index + 1 :]]), True


def rechained(tamper: Tamper) -> Tamper:
    """The tampering, then every digest computed again, as someone who knew
    the format would: only the replay and the recorder can catch it."""

    def tampered(lines: Lines, chooser: random.Random) -> tuple[str, bool]:
        text, _ = tamper(lines, chooser)
        digest, out = CHAIN_START, []
        for line in text.splitlines():
            entry = json.loads(line)
            entry.pop("digest", None)
            digest = chained(digest, entry)
            out.append(json.dumps({**entry, "digest": digest}))
        return _text(out), False

    return tampered


TAMPERINGS: dict[str, Tamper] = {
    "change a field": change_field,
    "delete lines inside": delete_inside,
    "duplicate a line": duplicate,
    "reorder lines": reorder,
    "swap frames": swap_frames,
    "cut at a byte": cut_at_a_byte,
    "keep a prefix": keep_a_prefix,
    "strip the digests": strip_digests,
    "damage a line": damage_a_line,
    "change a field, digests redone": rechained(change_field),
    "delete lines, digests redone": rechained(delete_inside),
    "duplicate a line, digests redone": rechained(duplicate),
    "swap frames, digests redone": rechained(swap_frames),
}


def resume(roll: Path) -> None:
    """What ``--resume`` does: open the journal, shoot what is left."""
    journal = Journal.open(roll)
    header = journal.header()
    assert header is not None
    pictures = header["pictures"]
    codes = CODES if pictures % 2 == 0 else CODES[:1]
    with simulated_rig(roll) as rig:
        Shoot(rig.recorder, rig.framebuffer, journal, codes, pictures, FILMS["K25"]).run()


CASES = 260


def test_random_tamperings_resume_correctly_or_are_refused_before_any_exposure(
    tmp_path: Path, bases: list[Base]
) -> None:
    chooser = random.Random(1984)
    outcomes: dict[str, dict[str, int]] = {name: {} for name in TAMPERINGS}
    for case in range(CASES):
        base = chooser.choice(bases)
        kind = chooser.choice(list(TAMPERINGS))
        roll = tmp_path / f"case-{case}"
        shutil.copytree(base.folder, roll)
        lines = (roll / NAME).read_text().splitlines()
        text, must_refuse = TAMPERINGS[kind](lines, chooser)
        (roll / NAME).write_text(text)
        header = json.loads(lines[0])
        before = camera_state(roll)
        where = f"case {case}: {kind} of {base.name!r}"
        try:
            resume(roll)
        except (JournalError, OutOfFilm) as error:
            message = str(error)
            assert "\n" not in message, where
            assert "cannot be resumed safely" in message or "left for" in message, where
            assert camera_state(roll) == before, f"{where}: exposed before refusing"
            outcome = "refused"
        else:
            assert not must_refuse, f"{where}: a changed journal was believed"
            check_roll(roll, Journal.open(roll).replay.header["pictures"])  # type: ignore[index]
            outcome = "resumed"
        assert header["pictures"] == base.pictures
        outcomes[kind][outcome] = outcomes[kind].get(outcome, 0) + 1
        shutil.rmtree(roll)
    print(json.dumps(outcomes, indent=1))
    refused = sum(counts.get("refused", 0) for counts in outcomes.values())
    resumed = sum(counts.get("resumed", 0) for counts in outcomes.values())
    # Both outcomes were exercised, and every kind was drawn.
    assert refused > CASES / 2 and resumed > 10, outcomes
    assert all(outcomes.values()), outcomes


def test_a_crash_cut_within_the_last_line_always_resumes(tmp_path: Path, bases: list[Base]) -> None:
    """What a crash leaves (the last line cut anywhere, or only its newline
    missing) is not a tampering: the resume finishes the roll."""
    chooser = random.Random(7)
    for case in range(24):
        base = bases[case % len(bases)]
        roll = tmp_path / f"cut-{case}"
        shutil.copytree(base.folder, roll)
        text = (roll / NAME).read_text()
        last = text.rindex("\n", 0, len(text) - 1) + 1
        (roll / NAME).write_text(text[: chooser.randint(last + 1, len(text) - 1)])
        resume(roll)
        check_roll(roll, base.pictures)
        shutil.rmtree(roll)


def test_an_old_journal_without_digests_is_refused(tmp_path: Path) -> None:
    (tmp_path / NAME).write_text(
        '{"event": "shoot", "pictures": 1, "film": "K25", "scenes": ["a.scn"]}\n'
        '{"event": "loaded", "film": "K25", "frames": 36}\n'
    )
    with pytest.raises(JournalError, match="from an older portray, without digests"):
        Journal.open(tmp_path)


def test_the_journal_is_refused_when_the_recorder_moved_on(
    tmp_path: Path, bases: list[Base]
) -> None:
    """A journal cut before its last advance, while the film has moved on
    twice (someone advanced it by hand): refused."""
    roll = tmp_path / "roll"
    shutil.copytree(bases[0].folder, roll)
    lines = (roll / NAME).read_text().splitlines()
    assert json.loads(lines[-1])["event"] == "advanced"
    (roll / NAME).write_text(_text(lines[:-1]))
    resume(roll)  # the advance a crash can leave out
    film = Roll.open(roll / "camera")
    assert film is not None
    film.current += 1
    film.save()
    with pytest.raises(JournalError, match="the recorder 4") as refused:
        resume(roll)
    assert "the journal has frame 3 in the gate" in str(refused.value)


# The two cases of the issue, and a prefix, on the command line.


@pytest.fixture(scope="module")
def shot_roll(tmp_path_factory: pytest.TempPathFactory) -> Path:
    roll = tmp_path_factory.mktemp("cli") / "roll"
    scene = str(SCENES / "glass8.scn")
    result = subprocess.run(
        [
            sys.executable,
            "-I",
            "-m",
            "portray",
            "shoot",
            scene,
            "--roll",
            str(roll),
            *TWO_FAST_FRAMES,
        ],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return roll


def _edit_done_frame(lines: Lines) -> Lines:
    entries = [json.loads(line) for line in lines]
    last_done = max(i for i, entry in enumerate(entries) if entry["event"] == "done")
    entries[last_done]["frame"] = 1
    return [json.dumps(entry) for entry in entries]


def _delete_exposed_and_done(lines: Lines) -> Lines:
    return [line for line in lines if json.loads(line)["event"] not in ("exposed", "done")]


def _cut_after_first_picture(lines: Lines) -> Lines:
    events = [json.loads(line)["event"] for line in lines]
    return lines[: events.index("done") + 1]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (_edit_done_frame, "the journal was changed after it was written"),
        (_delete_exposed_and_done, "the journal was changed after it was written"),
        (_cut_after_first_picture, "the journal disagrees with the recorder"),
    ],
)
def test_the_command_line_refuses_a_tampered_journal(
    tmp_path: Path, shot_roll: Path, cli: Cli, edit: Callable[[Lines], Lines], message: str
) -> None:
    roll = tmp_path / "roll"
    shutil.copytree(shot_roll, roll)
    (roll / NAME).write_text(_text(edit((roll / NAME).read_text().splitlines())))
    before = camera_state(roll)
    scene = str(SCENES / "glass8.scn")
    result = cli("shoot", scene, "--roll", str(roll), "--sim-speed", "1e9", "--resume")
    assert result.returncode == 1
    assert result.stderr.startswith("portray: error: ") and result.stderr.count("\n") == 1
    assert message in result.stderr and "start the shoot again in a new roll folder" in (
        result.stderr
    )
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    assert camera_state(roll) == before
    assert json.loads((roll / "roll.json").read_text())["pictures"] == {"0": 1, "1": 2}
