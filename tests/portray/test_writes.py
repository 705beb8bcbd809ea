"""Every output through one writer (issue 18, items 3 and 7): a write that
fails (a file-size limit, a full disk, an I/O error, an interrupt) is one
``portray: error:`` line naming the file and the cause, exit status 1,
nothing at the destination (an earlier file untouched) and no temporary
left; a group of files lands all or nothing; odd output names are refused
before any work.

The command-line cases run in ``write_driver.py``, which forks once per
command and sets RLIMIT_FSIZE in the fork; many limits are drawn at random
(seeded), and each case's expected outcome follows from the sizes of the
files the command writes without a limit: it succeeds exactly when every
file fits, and then writes exactly those bytes.
"""

from __future__ import annotations

import errno
import json
import os
import random
import re
import shutil
import socket
import stat
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from portray import atomic
from portray.atomic import WriteError, atomic_group, check_name, check_writable
from portray.display import load_profile, write_profile
from portray.imageio import write_image
from portray.libimg import write_libimg
from portray.palette import IndexedImage, write_indexed

if TYPE_CHECKING:
    from conftest import Cli

REPOSITORY = Path(__file__).resolve().parents[2]
GLASS8 = str(REPOSITORY / "scenes" / "glass8.scn")
DRIVER = Path(__file__).with_name("write_driver.py")
EFBIG = os.strerror(errno.EFBIG)
ENOSPC = os.strerror(errno.ENOSPC)
RENDER = ["render", GLASS8, "--size", "16x16", "--threads", "1"]


@dataclass
class Result:
    status: int
    stdout: str
    stderr: str


class Driver:
    """``write_driver.py``: commands in forks, each under its own limit."""

    def __init__(self) -> None:
        environment = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        self.process = subprocess.Popen(
            [sys.executable, "-B", "-I", str(DRIVER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=environment,
        )
        ready = self._reply()
        assert ready.get("ready"), ready

    def run(self, argv: list[str], cwd: Path, limit: int | None = None) -> Result:
        assert self.process.stdin is not None
        case = {"argv": argv, "cwd": str(cwd), "limit": limit}
        self.process.stdin.write(json.dumps(case) + "\n")
        self.process.stdin.flush()
        reply = self._reply()
        return Result(reply["status"], reply["stdout"], reply["stderr"])

    def _reply(self) -> dict[str, Any]:
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        assert line, "the write driver died"
        reply: dict[str, Any] = json.loads(line)
        return reply

    def close(self) -> None:
        assert self.process.stdin is not None
        assert self.process.stdout is not None
        self.process.stdin.close()
        self.process.wait(timeout=60)
        self.process.stdout.close()


@pytest.fixture(scope="module")
def driver() -> Iterator[Driver]:
    running = Driver()
    yield running
    running.close()


@pytest.fixture(scope="module")
def inputs(driver: Driver, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("inputs")
    for name in ("in.exr", "in.png"):
        result = driver.run([*RENDER, "-o", name], folder)
        assert result.status == 0, result.stderr
    (folder / "s.scn").write_text((REPOSITORY / "scenes" / "glass8.scn").read_text())
    return folder


# The commands, each with the files it writes (relative to its folder);
# "{in}" is the folder of inputs.
COMMANDS: dict[str, tuple[list[str], list[str]]] = {
    "render .png": ([*RENDER, "-o", "x.png"], ["x.png"]),
    "render .exr": ([*RENDER, "-o", "x.exr"], ["x.exr"]),
    "render .tif": ([*RENDER, "-o", "x.tif"], ["x.tif"]),
    "render .jpg": ([*RENDER, "-o", "x.jpg"], ["x.jpg"]),
    "render LIBIMG": ([*RENDER, "-o", "x"], ["x.red", "x.grn", "x.blu"]),
    "render LIBIMG --rle": ([*RENDER, "-o", "x", "--rle"], ["x.red", "x.grn", "x.blu"]),
    "convert to .tif": (["convert", "{in}/in.exr", "y.tif"], ["y.tif"]),
    "convert to LIBIMG": (["convert", "{in}/in.exr", "y"], ["y.red", "y.grn", "y.blu"]),
    "dither": (["dither", "{in}/in.png", "-o", "d"], ["d.idx", "d.clut"]),
    "mclut --preview .png": (
        ["mclut", "{in}/in.png", "-o", "m", "--preview", "m.png"],
        ["m.idx", "m.clut", "m.png"],
    ),
    "mclut --preview .exr": (
        ["mclut", "{in}/in.png", "-o", "m", "--preview", "m.exr", "--rle"],
        ["m.idx", "m.clut", "m.exr"],
    ),
    "display --video": (
        ["display", "{in}/in.png", "--framebuffer", "comtal", "--video", "v.png"],
        ["v.png"],
    ),
    "compile": (["compile", "{in}/s.scn", "-o", "s.csd", "-f"], ["s.csd"]),
}
CASES_PER_COMMAND = {"display --video": 8}
CASES = 14


def _argv(command: str, inputs: Path) -> list[str]:
    return [part.replace("{in}", str(inputs)) for part in COMMANDS[command][0]]


# One of COMMANDS run in a folder, under a file-size limit when one is given.
Run = Callable[[str, Path, int | None], Result]
# What each command writes, file by file.
References = dict[str, dict[str, bytes]]


@pytest.fixture(scope="module")
def run(driver: Driver, inputs: Path) -> Run:
    def run_command(command: str, folder: Path, limit: int | None = None) -> Result:
        return driver.run(_argv(command, inputs), folder, limit)

    return run_command


@pytest.fixture(scope="module")
def references(run: Run, tmp_path_factory: pytest.TempPathFactory) -> References:
    """What each command writes without a limit (twice: it must be the same)."""
    found: References = {}
    for command, (_, outputs) in COMMANDS.items():
        runs = []
        for _ in range(2):
            folder = tmp_path_factory.mktemp("reference")
            result = run(command, folder, None)
            assert result.status == 0, (command, result.stderr)
            assert sorted(os.listdir(folder)) == sorted(outputs), command
            runs.append(_snapshot(folder))
        assert runs[0] == runs[1], f"{command} does not write the same bytes twice"
        found[command] = runs[0]
    return found


def _limits(rng: random.Random, sizes: list[int], count: int) -> list[int]:
    """Limits below, at and just around each file's size, and anywhere."""
    largest = max(sizes)
    limits = [0, largest - 1, largest, largest + rng.randint(1, 1 << 16)]
    while len(limits) < count:
        kind = rng.random()
        if kind < 0.4:
            size = rng.choice(sizes)
            limits.append(max(0, size + rng.randint(-16, 16)))
        elif kind < 0.6:
            limits.append(rng.randint(0, 64))
        else:
            limits.append(rng.randint(0, largest + largest // 4))
    return limits


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {name: _undated((folder / name).read_bytes()) for name in sorted(os.listdir(folder))}


def _undated(data: bytes) -> bytes:
    """OpenEXR and TIFF stamp each file with the time it was written
    (capDate, DateTime): those blanked, so that two writes compare."""
    return STAMP.sub(b"0000:00:00 00:00:00", data)


STAMP = re.compile(rb"\d{4}:\d\d:\d\d \d\d:\d\d:\d\d")


def _assert_one_error_line(result: Result, names: list[str], cause: str) -> None:
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    line = lines[0]
    assert line.startswith("portray: error: "), line
    assert "Traceback" not in line and "internal error" not in line, line
    assert any(name in line for name in names), (names, line)
    assert cause in line, (cause, line)


def _earlier(name: str, rng: random.Random) -> bytes:
    """An earlier file at a destination (for compile, one it may replace)."""
    head = b"V portray-csd 1\n# " if name.endswith(".csd") else b""
    return head + rng.randbytes(rng.randint(1, 40)).hex().encode()


STATS: dict[str, dict[str, int]] = {}


def _count(command: str, what: str) -> None:
    STATS.setdefault(command, {}).setdefault(what, 0)
    STATS[command][what] += 1


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_file_size_limit_fails_cleanly_or_writes_everything(
    command: str, run: Run, references: References, tmp_path: Path
) -> None:
    rng = random.Random(f"limits {command}")
    # Every case in one folder, where the reference is written too: a
    # compiled scene names its source relative to its own folder.
    folder = tmp_path / "case"
    folder.mkdir()
    assert run(command, folder, None).status == 0
    expected = _snapshot(folder)
    assert expected == references[command] or command == "compile"
    shutil.rmtree(folder)
    outputs = list(expected)
    sizes = [len(data) for data in expected.values()]
    for limit in _limits(rng, sizes, CASES_PER_COMMAND.get(command, CASES)):
        folder.mkdir()
        if rng.random() < 0.5:
            for name in outputs:
                (folder / name).write_bytes(_earlier(name, rng))
        before = _snapshot(folder)
        result = run(command, folder, limit)
        after = _snapshot(folder)
        shutil.rmtree(folder)
        assert result.status >= 0, f"{command} under {limit} bytes died by signal {-result.status}"
        if all(size <= limit for size in sizes):
            assert result.status == 0, (command, limit, result.stderr)
            assert after == {**before, **expected}, (command, limit, sorted(after))
            _count(command, "written")
        else:
            assert result.status == 1, (command, limit, result.status, result.stderr)
            _assert_one_error_line(result, outputs, EFBIG)
            assert after == before, (command, limit, sorted(after), result.stderr)
            _count(command, "refused")
    assert STATS[command].get("written", 0) >= 2 and STATS[command].get("refused", 0) >= 2


def test_the_installed_command_is_not_killed_by_sigxfsz(tmp_path: Path) -> None:
    """Outside the driver: the real entry point, limits set before exec."""
    import resource

    def limited(limit: int) -> Callable[[], None]:
        def apply() -> None:
            hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))

        return apply

    rng = random.Random(18)
    for number, output in enumerate(["x.png", "x.exr", "x.jpg", "x", "x.tif"]):
        folder = tmp_path / f"case-{number}"
        folder.mkdir()
        limit = rng.randint(0, 200)
        result = subprocess.run(
            [sys.executable, "-B", "-I", "-m", "portray", *RENDER, "-o", output],
            capture_output=True,
            text=True,
            cwd=folder,
            preexec_fn=limited(limit),
            check=False,
            timeout=120,
        )
        assert result.returncode == 1, (output, limit, result.returncode, result.stderr)
        assert result.stderr.count("\n") == 1 and result.stderr.startswith("portray: error: ")
        assert EFBIG in result.stderr and "Traceback" not in result.stderr
        assert os.listdir(folder) == []


# A small tmpfs: a real full disk (ENOSPC). Needs root and mount, so it is
# skipped where either is missing.


@pytest.fixture(scope="module")
def small_disk(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    mount_point = tmp_path_factory.mktemp("small-disk")
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mount_point)],
        capture_output=True,
        check=False,
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", str(mount_point)], check=False)


def _fill(disk: Path, leave: int) -> None:
    """Fills the disk but for about ``leave`` bytes."""
    room = os.statvfs(disk)
    wanted = max(0, room.f_bavail * room.f_frsize - leave)
    descriptor = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    try:
        while wanted > 0:
            wanted -= os.write(descriptor, bytes(min(wanted, 1 << 16)))
    except OSError as error:
        assert error.errno == errno.ENOSPC, error
    finally:
        os.close(descriptor)


@pytest.mark.parametrize(
    "command",
    ["render .png", "render .exr", "render .tif", "render LIBIMG", "mclut --preview .exr"],
)
def test_a_full_disk_fails_cleanly_or_writes_everything(
    command: str, run: Run, references: References, small_disk: Path
) -> None:
    rng = random.Random(f"full disk {command}")
    expected = references[command]
    total = sum(len(data) for data in expected.values())
    outcomes = set()
    room = [
        0,
        2 * total + 65536,
        0,
        rng.randint(0, total),
        2 * total + 65536,
        rng.randint(0, total),
    ]
    for number, leave in enumerate(room):
        folder = small_disk / f"case-{number}"
        folder.mkdir()
        if number % 2:
            for name in expected:
                (folder / name).write_bytes(_earlier(name, rng))
        before = _snapshot(folder)
        _fill(small_disk, leave)
        result = run(command, folder, None)
        (small_disk / "filler").unlink()
        after = _snapshot(folder)
        if result.status == 0:
            assert after == {**before, **expected}, (command, sorted(after))
        else:
            assert result.status == 1, (command, result.status, result.stderr)
            _assert_one_error_line(result, list(expected), ENOSPC)
            assert after == before, (command, sorted(after))
        outcomes.add(result.status)
        for name in os.listdir(folder):
            (folder / name).unlink()
        folder.rmdir()
    assert outcomes == {0, 1}, f"{command}: the disk sizes tried gave only {outcomes}"


# Odd output names, for every command that writes.


def _odd_destinations(folder: Path) -> dict[str, str]:
    """Names that must be refused, by kind."""
    fifo = folder / "fifo.png"
    os.mkfifo(fifo)
    sock = folder / "socket.png"
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(sock))
    server.close()
    (folder / "a-folder.png").mkdir()
    (folder / "plain-file").write_bytes(b"x")
    for name, target in [
        ("to-full.png", "/dev/full"),
        ("to-null", "/dev/null"),
        ("to-fifo.png", str(fifo)),
        ("to-folder.png", str(folder / "a-folder.png")),
    ]:
        os.symlink(target, folder / name)
    return {
        "empty": "",
        "dot": ".",
        "dot dot": "..",
        "an extension only": ".exr",
        "a channel extension only": ".red",
        "two dots and an extension": "..png",
        "a trailing dot": "x.",
        "a trailing slash": "newfolder/",
        "a device": "/dev/full",
        "a device as LIBIMG": "/dev/full",
        "the null device": "/dev/null",
        "a FIFO": str(fifo),
        "a socket": str(sock),
        "a folder": str(folder / "a-folder.png"),
        "a link to a device": str(folder / "to-full.png"),
        "a link to /dev/null": str(folder / "to-null"),
        "a link to a FIFO": str(folder / "to-fifo.png"),
        "a link to a folder": str(folder / "to-folder.png"),
        "a missing folder": str(folder / "missing" / "x.png"),
        "a file as a folder": str(folder / "plain-file" / "x.png"),
    }


def _odd_argv(command: str, name: str, inputs: Path) -> list[str]:
    table: dict[str, list[str]] = {
        "render": [*RENDER, "-o", name],
        "convert": ["convert", f"{inputs}/in.exr", name],
        "dither": ["dither", f"{inputs}/in.png", "-o", name],
        "mclut --preview": ["mclut", f"{inputs}/in.png", "-o", "m", "--preview", name],
        "display --video": ["display", f"{inputs}/in.png", "--framebuffer", "fb8", "--video", name],
        "compile": ["compile", f"{inputs}/s.scn", "-o", name, "-f"],
        "calibrate -o": ["calibrate", "-o", name],
        "calibrate --report": ["calibrate", "-o", "p.json", "--report", name],
        "shoot --roll": ["shoot", f"{inputs}/s.scn", "--roll", name],
    }
    return table[command]


ODD_COMMANDS = [
    "render",
    "convert",
    "dither",
    "mclut --preview",
    "display --video",
    "compile",
    "calibrate -o",
    "calibrate --report",
    "shoot --roll",
]
# A roll folder may have any name a folder may have; only these are refused.
ROLL_REFUSED = {
    "empty",
    "a device",
    "a device as LIBIMG",
    "the null device",
    "a FIFO",
    "a socket",
    "a link to a device",
    "a link to /dev/null",
    "a link to a FIFO",
    "a file as a folder",
}


def test_odd_output_names_are_refused_before_any_work(
    driver: Driver, inputs: Path, tmp_path: Path
) -> None:
    rng = random.Random("odd names")
    devices = sorted(os.listdir("/dev"))
    cases = 0
    for number in range(6):
        folder = tmp_path / f"set-{number}"
        folder.mkdir()
        odd = _odd_destinations(folder)
        for kind, name in odd.items():
            command = rng.choice(ODD_COMMANDS)
            if command == "shoot --roll" and kind not in ROLL_REFUSED:
                continue
            before = _tree(folder)
            result = driver.run(_odd_argv(command, name, inputs), folder)
            cases += 1
            assert result.status in (1, 2), (command, kind, name, result.status, result.stdout)
            lines = result.stderr.splitlines()
            assert len(lines) == 1 and "error: " in lines[0], (command, kind, result.stderr)
            assert lines[0].startswith("portray"), lines
            assert "Traceback" not in result.stderr and "internal error" not in result.stderr
            assert _tree(folder) == before, (command, kind, name)
            assert sorted(os.listdir("/dev")) == devices, (command, kind, "wrote into /dev")
    assert cases >= 100


def _tree(folder: Path) -> list[tuple[str, int]]:
    return sorted(
        (str(path.relative_to(folder)), path.lstat().st_mode) for path in folder.rglob("*")
    )


@pytest.mark.parametrize(
    "name, problem",
    [
        ("", "give the name of a file"),
        (".", "give the name of a file"),
        ("a/..", "give the name of a file"),
        ("a/.", "give the name of a file"),
        ("/", "give the name of a file"),
        (".exr", "nothing before its extension"),
        ("out/.png", "nothing before its extension"),
        ("...exr", "nothing before its extension"),
        ("x.", "ends with a dot"),
        ("out/", "ends with a slash"),
        ("x\0.png", "NUL byte"),
    ],
)
def test_names_without_a_stem_are_refused(name: str, problem: str) -> None:
    with pytest.raises(WriteError, match=problem):
        check_name(name)


@pytest.mark.parametrize("name", ["x", "x.png", ".hidden.png", "a.b.exr", "x.red", "thing.idx"])
def test_ordinary_names_pass(name: str) -> None:
    assert check_name(name) == Path(name)


def test_a_symbolic_link_to_a_file_is_written_through(tmp_path: Path) -> None:
    (tmp_path / "real").mkdir()
    link = tmp_path / "link.json"
    os.symlink(tmp_path / "real" / "p.json", link)
    assert check_writable(link) == tmp_path / "real" / "p.json"
    write_profile(link, load_profile("srgb"))
    assert link.is_symlink() and (tmp_path / "real" / "p.json").stat().st_size > 0
    assert sorted(os.listdir(tmp_path)) == ["link.json", "real"]


# The writer itself, in this process: faults injected into the system calls
# that portray.atomic makes, at random points of random groups of outputs.


class FaultyOs:
    """``os`` for portray.atomic, with call number ``at`` of ``call`` failing
    (``at`` -1: every write short, none failing); ``where`` is the function
    of portray.atomic that met the fault."""

    def __init__(self, call: str, at: int, error: BaseException) -> None:
        self.call, self.at, self.error = call, at, error
        self.calls = 0
        self.where: str | None = None

    def __getattr__(self, name: str) -> Any:
        real = getattr(os, name)
        if name != self.call:
            return real

        def faulty(*arguments: Any, **keywords: Any) -> Any:
            self.calls += 1
            if self.calls == self.at:
                self.where = sys._getframe(1).f_code.co_name
                raise self.error
            if name == "write" and self.at < 0 and len(arguments[1]) > 1:
                # A short write: the caller must go on with the rest.
                return real(arguments[0], arguments[1][: len(arguments[1]) // 2])
            return real(*arguments, **keywords)

        return faulty


def _writes(rng: random.Random, folder: Path) -> list[tuple[list[str], Callable[..., object]]]:
    """Random outputs to write together: each the files it makes and how."""
    pixels8 = np.frombuffer(rng.randbytes(4 * 4 * 3), dtype=np.uint8)
    plane = np.frombuffer(rng.randbytes(16), dtype=np.uint8).reshape(4, 4)
    rgb = np.frombuffer(rng.randbytes(48), dtype=np.uint8).reshape(4, 4, 3)
    floats = np.asarray([rng.random() for _ in range(48)], dtype=np.float32).reshape(4, 4, 3)
    table = np.frombuffer(rng.randbytes(768), dtype=np.uint8).reshape(256, 3)
    data = rng.randbytes(rng.randint(0, 9000))
    choices: list[tuple[list[str], Callable[..., object]]] = [
        (["b.bin"], lambda g: atomic.write_bytes_atomically(folder / "b.bin", data, g)),
        (["t.txt"], lambda g: atomic.write_text_atomically(folder / "t.txt", "é\n" * 40, g)),
        (["p.json"], lambda g: write_profile(folder / "p.json", load_profile("comtal-crt"), g)),
        (["i.png"], lambda g: write_image(folder / "i.png", pixels8.reshape(4, 4, 3), None, g)),
        (["f.exr"], lambda g: write_image(folder / "f.exr", floats, None, g)),
        (
            ["c.red", "c.grn", "c.blu"],
            lambda g: write_libimg(folder / "c", rgb, rng.random() < 0.5, g),
        ),
        (
            ["n.idx", "n.clut"],
            lambda g: write_indexed(folder / "n", IndexedImage(plane, table, 256), False, g),
        ),
    ]
    return rng.sample(choices, rng.randint(1, 4))


CALLS = ["write", "fsync", "replace", "chmod", "open", "link", "fstat"]
ERRORS = [errno.ENOSPC, errno.EFBIG, errno.EIO, errno.EDQUOT]
# Faults the writer may pass over: no hard link for the undo (it then
# removes a new file instead; an interrupt there stops the group before any
# rename), and the folder's fsync after the renames (the files are in place
# by then, also when an interrupt comes there).
PASSED_OVER = {"_keep", "_sync_folder"}


def test_groups_land_whole_or_not_at_all(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = random.Random(1984)
    outcomes = {"written": 0, "refused": 0, "interrupted": 0}
    for number in range(300):
        folder = tmp_path / f"case-{number}"
        folder.mkdir()
        writes = _writes(rng, folder)
        names = [name for files, _ in writes for name in files]
        for name in names:
            if rng.random() < 0.5:
                (folder / name).write_bytes(rng.randbytes(rng.randint(1, 30)))
        before = _snapshot(folder)
        interrupt = rng.random() < 0.2
        code = rng.choice(ERRORS)
        error: BaseException = (
            KeyboardInterrupt() if interrupt else OSError(code, os.strerror(code))
        )
        call = rng.choice(CALLS)
        faulty = FaultyOs(call, rng.choice([-1, 1, 1, 2, 2, 3, 4, 6, 9]), error)
        monkeypatch.setattr(atomic, "os", faulty)
        try:
            with atomic_group() as group:
                for _, write in writes:
                    write(group)
        except KeyboardInterrupt:
            outcome = "interrupted"
        except WriteError as failure:
            outcome = "refused"
            assert any(name in str(failure) for name in names), str(failure)
            assert os.strerror(code) in str(failure), (call, str(failure))
        else:
            outcome = "written"
        finally:
            monkeypatch.setattr(atomic, "os", os)
        after = _snapshot(folder)
        if faulty.where in PASSED_OVER:
            assert outcome != "refused", (call, faulty.where)
            if faulty.where == "_sync_folder":
                outcome = "written"
            elif outcome != "interrupted":
                assert outcome == "written"
        else:
            assert (faulty.where is None) == (outcome == "written"), (call, faulty.at, outcome)
        if outcome == "written":
            assert sorted(after) == sorted(set(before) | set(names))
            assert all(after[name] != before.get(name) for name in names if name in before)
        else:
            assert after == before, (call, faulty.at, outcome, sorted(after))
        outcomes[outcome] += 1
    assert min(outcomes.values()) >= 20, outcomes


def test_a_library_file_cut_short_is_never_put_in_place(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As a full disk does to OpenEXR and libtiff, which may report success:
    the temporary is cut after the library wrote it; the check reads it back."""
    from portray import imageio

    rng = random.Random(7)
    real = imageio._check_read_back
    cut: list[int] = []

    def cut_short(*arguments: Any) -> None:
        name = Path(arguments[2])
        size = name.stat().st_size
        cut.append(rng.randint(0, size - 1))
        os.truncate(name, cut[-1])
        real(*arguments)

    monkeypatch.setattr(imageio, "_check_read_back", cut_short)
    for number in range(60):
        suffix = rng.choice([".exr", ".tif", ".hdr"])
        pixels = np.asarray([rng.random() for _ in range(8 * 8 * 3)], np.float32).reshape(8, 8, 3)
        if suffix == ".tif":
            pixels = (pixels * 65535).astype(np.uint16)
        path = tmp_path / f"p{number}{suffix}"
        with pytest.raises(WriteError, match=f"p{number}{suffix}: cannot write"):
            write_image(path, pixels)
        assert os.listdir(tmp_path) == [], (suffix, cut[-1])


def test_library_noise_on_standard_error_is_kept_for_the_error(
    capfd: pytest.CaptureFixture[str],
) -> None:
    from portray.imageio import captured_stderr

    with captured_stderr() as noise:
        os.write(2, b"Output file write error --- out of disk space?\n")
    assert noise == ["Output file write error --- out of disk space?\n"]
    assert capfd.readouterr().err == ""


def test_a_folder_that_cannot_be_made_is_refused_before_work(tmp_path: Path) -> None:
    (tmp_path / "file").write_bytes(b"")
    with pytest.raises(WriteError, match="is not a folder"):
        atomic.check_folder(tmp_path / "file" / "roll")
    atomic.check_folder(tmp_path / "new" / "roll")
    assert sorted(os.listdir(tmp_path)) == ["file"]


def test_the_simulated_roll_reports_the_file_it_cannot_keep(tmp_path: Path) -> None:
    """The camera's film (recorder/sim/roll.py) under a file-size limit: each
    exposure rewrites its frame's file; one that does not fit is refused,
    naming the file, and the frame file before it stays."""
    script = f"""
import resource, sys, os
import numpy as np
from pathlib import Path
from recorder.sim.roll import Roll, FilmStoreError
store = Path({str(tmp_path / "camera")!r})
roll = Roll(film="K25", length=2, height=8, width=8, store=store)
roll.save()
roll.expose(np.ones((3, 8, 8), np.float32), "R")
kept = (store / "frame-001.npz").read_bytes()
hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
resource.setrlimit(resource.RLIMIT_FSIZE, (len(kept) - 1, hard))
try:
    roll.expose(np.ones((3, 8, 8), np.float32), "G")
except FilmStoreError as error:
    print(error)
resource.setrlimit(resource.RLIMIT_FSIZE, (hard, hard))
assert (store / "frame-001.npz").read_bytes() == kept
assert sorted(os.listdir(store)) == ["camera.json", "frame-001.npz"], os.listdir(store)
reopened = Roll.open(store)
assert reopened is not None and reopened.frames[0].exposures == "R"
"""
    result = subprocess.run(
        [sys.executable, "-B", "-I", "-c", script], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    assert "frame-001.npz: cannot write: " + EFBIG in result.stdout


# The profile and its report landing together under any size limit:
# tests/calibration/test_report.py.


def test_calibrate_refuses_its_outputs_before_the_session(tmp_path: Path, cli: Cli) -> None:
    """The session takes about a minute; these fail at once."""
    for arguments in [
        ["-o", str(tmp_path / "missing" / "p.json")],
        ["-o", str(tmp_path / "p.json"), "--report", "/dev/full"],
        ["-o", str(tmp_path / "p.json"), "--report", str(tmp_path / ".png")],
        ["-o", str(tmp_path / "p.json"), "--keep-photos", "/dev/null"],
    ]:
        started = time.perf_counter()
        result = cli("calibrate", *arguments)
        assert time.perf_counter() - started < 20, arguments
        assert result.returncode == 1 and result.stderr.startswith("portray: error: ")
        assert result.stderr.count("\n") == 1, result.stderr
    assert os.listdir(tmp_path) == []


def test_permissions_follow_the_umask(tmp_path: Path) -> None:
    atomic.write_text_atomically(tmp_path / "x.txt", "x")
    mode = stat.S_IMODE((tmp_path / "x.txt").stat().st_mode)
    assert mode == 0o666 & ~atomic._umask()
