"""Bounded work and clear stops for `portray shoot`: every mistake a user
can make on its command line is one `portray: error:` line before anything
is rendered or exposed; more frames than a roll holds are refused before
the render; a picture is held once however many frames show it; a
recorder that spoils frame after frame is stopped after a few; a frame
buffer's line hanging up mid-load is a device error; and Ctrl-C stops a
shoot promptly with a journal that --resume finishes."""

from __future__ import annotations

import json
import os
import pty
import random
import signal
import subprocess
import sys
import threading
import time
import tty
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from devices.errors import DeviceError
from devices.sim.matrix3000 import CameraFaults
from portray.errors import PortrayError
from recorder.exposure import SPOILED_IN_A_ROW, Shoot, ShootError
from recorder.films import FILMS
from recorder.journal import Journal
from recorder.rig import simulated_rig
from recorder.sim.roll import Roll

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SCENE = str(SCENES / "glass8.scn")
K25 = FILMS["K25"]
FAST = ("--frames", "2", "--sim-speed", "1e9")


def _one_error_line(result: subprocess.CompletedProcess[str]) -> str:
    assert result.returncode == 1, (result.returncode, result.stderr)
    assert result.stderr.startswith("portray: error: "), result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    return result.stderr


def _bad_inputs(folder: Path) -> list[tuple[list[str], str]]:
    """Arguments and a piece of the message each must give."""
    file = folder / "a-file"
    file.write_text("not a roll\n")
    hollow = folder / "journal-is-a-folder"
    (hollow / "journal.jsonl").mkdir(parents=True)
    endless = folder / "journal-is-dev-zero"
    endless.mkdir()
    (endless / "journal.jsonl").symlink_to("/dev/zero")
    roll = str(folder / "roll")
    shoot = ["shoot", SCENE, "--roll", roll]
    real = [*shoot, "--port", "/dev/null"]
    targets = ["calibrate", "--shoot-targets", roll, "--port", "/dev/null"]
    fb8 = ["--framebuffer", "fb8"]
    return [
        (["shoot", SCENE, "--roll", str(file)], "a-file"),
        (["shoot", SCENE, "--roll", str(file / "inside")], "a-file"),
        (["calibrate", "--shoot-targets", str(file)], "a-file"),
        (["shoot", SCENE, "--roll", str(hollow)], "not a regular file"),
        (["shoot", SCENE, "--roll", str(endless), "--resume"], "not a regular file"),
        (real, "/dev/null: cannot open"),
        (targets, "/dev/null: cannot open"),
        ([*real, *fb8], "add --framebuffer-port"),
        ([*targets, *fb8], "add --framebuffer-port"),
        ([*shoot, "--framebuffer-port", "/dev/null"], "go with a real recorder's --port"),
        ([*real, "--framebuffer-port", "/dev/null"], "add --framebuffer fb8"),
        ([*real, "--framebuffer-usb", "12:zz"], "--framebuffer-usb '12:zz'"),
        ([*real, *fb8, "--framebuffer-port", "/dev/null", "--framebuffer-usb", "1:2"], "a Comtal"),
        ([*shoot, "--frames", "100000"], "100000 pictures (1 scene(s) x --frames 100000) do not"),
        ([*shoot, "--frames", "37"], "Kodachrome 25 (35 mm slide) has 36 frames"),
        # Counted, not listed: a 20-digit count is answered at once.
        ([*shoot, "--frames", "9" * 20], f"{'9' * 20} pictures (1 scene(s) x --frames"),
        (["shoot", SCENE, *shoot[1:], "--frames", "19"], "38 pictures (2 scene(s) x --frames 19)"),
        ([*shoot, "--sim-speed", "0"], "--sim-speed must be positive"),
        ([*shoot, "--resume"], "no shoot here to resume"),
    ]


def test_every_bad_shoot_input_is_one_error_line(tmp_path: Path, cli: Cli) -> None:
    cases = _bad_inputs(tmp_path)
    for arguments, message in cases:
        started = time.monotonic()
        result = cli(*arguments)
        assert message in _one_error_line(result), (arguments, result.stderr)
        # Refused before the render, or straight after it: never hours of work.
        assert time.monotonic() - started < 60, arguments
    assert not (tmp_path / "roll" / "journal.jsonl").exists()
    assert len(cases) == 19


@pytest.fixture(scope="module")
def two_pictures() -> np.ndarray:
    return np.stack([np.full((512, 512, 3), value, dtype=np.uint8) for value in (60, 220)])


def test_a_picture_is_held_once_however_many_frames_show_it(
    tmp_path: Path, two_pictures: np.ndarray
) -> None:
    """Two scenes on three frames each: the codes hold two pictures, and
    frames 1-3 show the first, 4-6 the second."""
    with simulated_rig(tmp_path) as rig:
        job = Shoot(rig.recorder, rig.framebuffer, Journal.open(tmp_path), two_pictures, 6, K25)
        job.run()
    film = Roll.open(tmp_path / "camera")
    assert film is not None
    means = [float(film.latent(index).mean()) for index in range(6)]
    assert means[0] == means[1] == means[2] < means[3] == means[4] == means[5], means
    # The film in a folder holds one frame's latent image in memory, not six.
    assert len(film._latent) == 1


def _record_commands(rig: Any) -> list[str]:
    sent: list[str] = []
    send = rig.recorder._send

    def recording(text: str, duration: float = 0.0) -> str:
        sent.append(text)
        reply: str = send(text, duration)
        return reply

    rig.recorder._send = recording
    return sent


@pytest.mark.parametrize("fault", ["interrupted", "doubled"])
def test_a_recorder_that_spoils_every_frame_is_stopped(
    tmp_path: Path, two_pictures: np.ndarray, fault: str
) -> None:
    """Every exposure interrupted (video sync lost), or made twice: the
    shoot stops after a few spoiled frames in a row, not at the roll's end,
    and what the journal says is resumable."""
    faults = CameraFaults(sync_loss=1.0) if fault == "interrupted" else None
    with simulated_rig(tmp_path, camera_faults=faults) as rig:
        camera = rig.camera
        assert camera is not None
        if fault == "doubled":
            expose = camera._expose

            def twice(scheduled: str | None) -> str:
                expose(scheduled)
                return expose(scheduled)

            camera._expose = twice  # type: ignore[method-assign]
        sent = _record_commands(rig)
        with pytest.raises(ShootError, match=f"{SPOILED_IN_A_ROW} frames in a row were spoiled"):
            Shoot(rig.recorder, rig.framebuffer, Journal.open(tmp_path), two_pictures, 2, K25).run()
        assert sent.count("X") == SPOILED_IN_A_ROW
        assert camera.roll is not None and camera.roll.current == SPOILED_IN_A_ROW
    journal = Journal.open(tmp_path)
    assert journal.spoiled_frames() == set(range(1, SPOILED_IN_A_ROW + 1))
    assert journal.done_pictures() == {}
    # The recorder mended: the resume shoots both pictures on the next frames.
    with simulated_rig(tmp_path) as rig:
        Shoot(rig.recorder, rig.framebuffer, journal, two_pictures, 2, FILMS["K25"]).run()
    assert Journal.open(tmp_path).done_pictures() == {0: 4, 1: 5}


def test_a_stopped_shoot_says_one_next_step(tmp_path: Path, two_pictures: np.ndarray) -> None:
    """How the shoot job words each way a shoot on the rig stops."""
    from recorder.exposure import OutOfFilm
    from recorder.roll_folder import RigChoice, shoot_on_rig

    journal = Journal.open(tmp_path)
    rig = RigChoice(sim_speed=1e9)

    def stop(error: Exception) -> Any:
        def job(rig: Any) -> None:
            if isinstance(error, ShootError) and journal.header() is None:
                journal.add(event="shoot", pictures=2, film="K25", frame=0, exposures="", left=None)
            raise error

        with pytest.raises(PortrayError) as stopped:
            shoot_on_rig(rig, tmp_path, journal, job, lambda missing: f"pictures {missing}")
        message = str(stopped.value)
        assert "\n" not in message
        return message

    assert stop(DeviceError("the line is dead")).endswith(
        "nothing was shot: put that right and run again"
    )
    message = stop(ShootError("3 frames in a row were spoiled"))
    assert message.startswith("3 frames in a row were spoiled; put that right")
    assert "run the same command again with --resume" in message
    out = stop(OutOfFilm("the roll ran out of film after frame 36", [4, 5]))
    assert out.endswith("load a new roll of film and shoot pictures [4, 5] into a new roll folder")
    assert "--resume" not in out


def _hanging_fb8(hang_up_after: int) -> tuple[Any, Any, threading.Thread]:
    """An 8-bit frame buffer (the simulator) on a pseudo-terminal whose
    line hangs up once ``hang_up_after`` bytes have arrived."""
    from devices.serial_transport import SerialTransport
    from devices.sim.fb8 import Fb8Simulator

    master, slave = pty.openpty()
    tty.setraw(slave)
    line = SerialTransport(os.ttyname(slave), baudrate=115200, timeout=0.2)
    os.close(slave)
    lock, open_ = threading.Lock(), [True]

    def send(data: bytes) -> None:
        with lock:
            if open_[0]:
                os.write(master, data)

    device = Fb8Simulator(send, None, None)

    def serve() -> None:
        received = 0
        while received < hang_up_after:
            try:
                data = os.read(master, 4096)
            except OSError:  # the driver gave up and closed its end
                break
            received += len(data)
            device.receive(data)
        with lock:
            open_[0] = False
            os.close(master)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    return line, device, thread


def test_a_frame_buffer_line_hanging_up_mid_load_is_a_device_error() -> None:
    """Hung up after any number of bytes of a load, the line fails with a
    DeviceError (once termios.error escaped from the driver)."""
    from devices.fb8 import Fb8Driver

    chooser = random.Random(5)
    picture = np.full((512, 512, 3), 100, dtype=np.uint8)
    picture[::7] = 30  # not one flat run: the load takes several commands
    points = [1, 6, *sorted(chooser.randrange(7, 6000) for _ in range(14))]
    for after in points:
        line, _, thread = _hanging_fb8(after)
        with line:
            with pytest.raises(DeviceError):
                Fb8Driver(line, resync_delay=0.01).show_channel_grey(picture, 0, None)
            thread.join(2)
    line, device, thread = _hanging_fb8(10**9)
    with line:
        Fb8Driver(line, resync_delay=0.01).show_channel_grey(picture, 0, None)
        assert np.array_equal(device.memory, picture[..., 0])
    assert len(points) == 16


def _check_finished_roll(roll: Path, pictures: int) -> None:
    """roll.json has every picture on its own frame, the film agrees, and
    no frame holds a channel twice."""
    summary = json.loads((roll / "roll.json").read_text())
    assert sorted(summary["pictures"]) == [str(picture) for picture in range(pictures)]
    assert len(set(summary["pictures"].values())) == pictures, summary
    film = Roll.open(roll / "camera")
    assert film is not None
    for frame in summary["pictures"].values():
        assert film.frames[frame - 1].exposures == "RGB", (frame, film.frames)
    for index, record in enumerate(film.frames):
        letters = record.exposures.upper()
        assert len(set(letters)) == len(letters), f"frame {index + 1}: {record.exposures}"
        if record.exposures:
            assert index + 1 in summary["spoiled"] or index + 1 in summary["pictures"].values()


def _resume(cli: Cli, roll: Path) -> None:
    resumed = cli("shoot", SCENE, "--roll", str(roll), "--sim-speed", "1e9", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    _check_finished_roll(roll, 2)


def _stop_a_shoot(
    roll: Path, lines: int, how: signal.Signals, speed: str
) -> subprocess.CompletedProcess[str]:
    """Starts a two-frame shoot with the simulated recorder's clock at
    ``speed`` and sends ``how`` once its journal has ``lines`` lines;
    returns how it ended."""
    argv = [sys.executable, "-I", "-m", "portray", "shoot", SCENE, "--roll", str(roll)]
    argv += ["--frames", "2", "--sim-speed", speed]
    process = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell that starts jobs in the background makes them ignore SIGINT.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    journal = roll / "journal.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if journal.exists() and journal.read_bytes().count(b"\n") >= lines:
            break
        time.sleep(0.01)
    assert process.poll() is None, "the shoot ended before the signal"
    process.send_signal(how)
    sent = time.monotonic()
    stdout, stderr = process.communicate(timeout=30)
    # Not held up by a simulated exposure (1.6 s of red) or filter move.
    assert time.monotonic() - sent < 1.0, f"{how.name} was not prompt"
    return subprocess.CompletedProcess(argv, process.returncode, stdout, stderr)


def test_ctrl_c_stops_a_shoot_promptly_and_resume_finishes_it(tmp_path: Path, cli: Cli) -> None:
    """SIGINT at seeded moments of a two-frame shoot in the recorder's real
    time: the process ends within a second, says how to go on, and
    --resume finishes the roll with every picture once."""
    chooser = random.Random(3)
    # Four lines: the red exposure (1.6 s) has begun; then a seeded moment.
    for case, lines in enumerate([4, chooser.randint(3, 7)]):
        roll = tmp_path / f"roll-{case}"
        stopped = _stop_a_shoot(roll, lines, signal.SIGINT, "1")
        assert stopped.returncode == 130, stopped.stderr
        assert "Traceback" not in stopped.stderr
        assert "with --resume to finish it" in stopped.stderr
        _resume(cli, roll)


def test_a_shoot_killed_at_any_moment_is_resumed(tmp_path: Path, cli: Cli) -> None:
    """SIGKILL (no clean-up at all: a line of the journal may be half
    written, the recorder's film half saved) at seeded moments: --resume
    finishes the roll with every frame exposed once."""
    chooser = random.Random(23)
    for case in range(3):
        roll = tmp_path / f"roll-{case}"
        stopped = _stop_a_shoot(roll, chooser.randint(1, 17), signal.SIGKILL, "10")
        assert stopped.returncode == -signal.SIGKILL
        _resume(cli, roll)


def _limited(limit: int) -> Any:
    def apply() -> None:
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))

    return apply


def test_a_full_disk_stops_a_shoot_with_one_line_and_resume_finishes_it(
    tmp_path: Path, cli: Cli
) -> None:
    """A file-size limit stands for a disk that fills: at seeded sizes that
    stop the journal's first line, a later line, the simulated film, or
    nothing, the shoot ends with one error line (no traceback from the
    recorder's thread) or succeeds; without the limit, --resume finishes
    the roll."""
    chooser = random.Random(18)
    # The journal's first line has some 330 bytes, and about 750 have been
    # written when the first exposure is made; a frame's film over 3 MB.
    bands = [(100, 300), (450, 700), (10_000, 3_000_000), (8_000_000, 9_000_000)]
    outcomes = []
    for case, (low, high) in enumerate(bands):
        roll = tmp_path / f"roll-{case}"
        limit = chooser.randrange(low, high)
        # -B: no bytecode written under the limit.
        argv = [sys.executable, "-B", "-I", "-m", "portray", "shoot", SCENE, "--roll", str(roll)]
        result = subprocess.run(
            [*argv, *FAST],
            capture_output=True,
            text=True,
            check=False,
            timeout=300,
            preexec_fn=_limited(limit),
        )
        if result.returncode == 0:
            outcomes.append("shot")
            _check_finished_roll(roll, 2)
            continue
        message = _one_error_line(result)
        assert "File too large" in message, message
        again = "run it again" in message or "nothing was shot" in message
        outcomes.append(f"{Path(message.split(':')[2]).name}, {'again' if again else 'resume'}")
        if again:
            # Nothing was shot: the same command, not --resume.
            again = cli("shoot", SCENE, "--roll", str(roll), *FAST)
            assert again.returncode == 0, again.stderr
            _check_finished_roll(roll, 2)
        else:
            assert "--resume" in message, message
            _resume(cli, roll)
    print(outcomes)
    assert outcomes[-1] == "shot" and len(set(outcomes)) == len(outcomes), outcomes
