"""`portray shoot` on the simulated rig: a slide that looks like the
render on both frame-buffer paths, and, for each fault at each step, a
journal and a resume that put every picture on exactly one clean frame
with no repeated or missing exposure."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from devices.errors import DeviceError
from devices.sim.matrix3000 import CameraFaults
from recorder.exposure import Shoot
from recorder.films import FILMS
from recorder.journal import Journal
from recorder.rig import simulated_rig
from recorder.sim.roll import Roll

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(scope="module")
def codes() -> np.ndarray:
    from portray.display import load_profile, xyz_to_device_codes
    from portray.rendering import RenderSettings, render

    result = render(
        str(SCENES / "glass8.scn"), RenderSettings(width=512, height=512, aa_threshold=None)
    )
    return xyz_to_device_codes(result.xyz, load_profile("film-recorder"), result.white)


@pytest.mark.parametrize("framebuffer", ["comtal", "fb8"])
def test_the_slide_looks_like_the_render(tmp_path: Path, framebuffer: str, cli: Cli) -> None:
    import colour

    from portray.imageio import read_image

    roll = tmp_path / "roll"
    scene = str(SCENES / "glass8.scn")
    result = cli(
        "shoot",
        scene,
        "--recorder",
        "matrix3000",
        "--framebuffer",
        framebuffer,
        "--roll",
        str(roll),
        "--sim-speed",
        "1e9",
    )
    assert result.returncode == 0, result.stderr
    assert "picture 1 on frame 1" in result.stdout
    assert cli("render", scene, "-o", str(tmp_path / "render.png")).returncode == 0
    render, _ = read_image(tmp_path / "render.png")
    slide, _ = read_image(roll / "frame-001.png")
    delta = colour.delta_E(
        colour.XYZ_to_Lab(colour.sRGB_to_XYZ(render)),
        colour.XYZ_to_Lab(colour.sRGB_to_XYZ(slide)),
        method="CIE 2000",
    )
    # Before any calibration: recognisably the same picture and colours.
    assert delta.mean() < 8 and np.percentile(delta, 95) < 12, (
        delta.mean(),
        np.percentile(delta, 95),
    )
    assert np.corrcoef(render[..., 1].ravel(), slide[..., 1].ravel())[0, 1] > 0.97
    assert (roll / "contact-sheet.png").exists() and (roll / "frame-001.exr").exists()
    assert json.loads((roll / "roll.json").read_text()) == {"pictures": {"0": 1}, "spoiled": []}
    steps = (roll / "shoot.log").read_text()
    assert steps.count(": X -> R") == 3 and ": A -> RF=002" in steps


def check_roll(roll: Path, pictures: int) -> dict[int, int]:
    """Every picture exactly once on a clean frame with R, G, B once each;
    no frame anywhere with a repeated exposure; every exposed frame is a
    picture's or marked spoiled."""
    journal = Journal.open(roll)
    film = Roll.open(roll / "camera")
    assert film is not None
    done = journal.done_pictures()
    assert sorted(done) == list(range(pictures))
    assert len(set(done.values())) == pictures
    spoiled = journal.spoiled_frames()
    for picture, frame in done.items():
        record = film.frames[frame - 1]
        assert record.exposures == "RGB" and not record.fogged, (picture, frame, record)
        assert frame not in spoiled
    for index, record in enumerate(film.frames):
        letters = record.exposures.upper()
        assert len(set(letters)) == len(letters), f"frame {index + 1} exposed twice: {record}"
        if record.exposures:
            assert index + 1 in spoiled or index + 1 in done.values(), (index + 1, record)
        # A frame only fogged (the door opened after the last picture) holds
        # no picture; the next shoot on the roll will find it fogged.
    return done


def shoot(
    roll: Path,
    codes: np.ndarray,
    pictures: int,
    faults: CameraFaults | None = None,
    framebuffer: str = "comtal",
) -> None:
    with simulated_rig(roll, framebuffer, camera_faults=faults) as rig:
        Shoot(
            rig.recorder, rig.framebuffer, Journal.open(roll), codes, pictures, FILMS["K25"]
        ).run()


def count_commands(tmp_path: Path, codes: np.ndarray) -> int:
    with simulated_rig(tmp_path / "count") as rig:
        Shoot(
            rig.recorder, rig.framebuffer, Journal.open(tmp_path / "count"), codes, 1, FILMS["K25"]
        ).run()
        assert rig.camera is not None
        return rig.camera.commands


@pytest.mark.parametrize("kind", ["door", "jam", "sync_loss", "ignore", "lose_reply"])
def test_every_fault_at_every_step_is_resumed_cleanly(
    tmp_path: Path, codes: np.ndarray, kind: str
) -> None:
    steps = count_commands(tmp_path, codes)
    assert steps >= 18
    for step in range(1, steps + 1):
        roll = tmp_path / f"{kind}-{step}"
        try:
            shoot(roll, codes, 1, CameraFaults(at={step: kind}))
        except DeviceError as error:
            assert "matrix3000" in str(error) or "door" in str(error), str(error)
            # The person fixes what failed (closes the door: a new camera
            # object comes up with it closed) and resumes.
            shoot(roll, codes, 1)
        check_roll(roll, 1)


def test_an_interrupted_process_is_resumed(tmp_path: Path, codes: np.ndarray) -> None:
    """Ctrl-C after each exposure of a two-picture shoot, then --resume."""
    for stop_after in range(1, 7):
        roll = tmp_path / f"stop-{stop_after}"

        def interrupt(count: list[int] = [0], stop_after: int = stop_after) -> None:  # noqa: B006
            count[0] += 1
            if count[0] == stop_after:
                raise KeyboardInterrupt

        with pytest.raises(KeyboardInterrupt), simulated_rig(roll) as rig:
            job = Shoot(
                rig.recorder,
                rig.framebuffer,
                Journal.open(roll),
                codes,
                2,
                FILMS["K25"],
                on_exposure=interrupt,
            )
            job.run()
        shoot(roll, codes, 2)
        done = check_roll(roll, 2)
        assert sorted(done.values()) == [1, 2], "an exposure finished cleanly spoils nothing"


def test_a_roll_too_short_is_refused_before_any_exposure(tmp_path: Path, codes: np.ndarray) -> None:
    from recorder.exposure import OutOfFilm

    roll = tmp_path / "short"
    with simulated_rig(roll) as rig:
        assert rig.camera is not None and rig.camera.roll is None
        rig.camera.load("K25", 2)
        with pytest.raises(OutOfFilm, match=r"has 2 frame\(s\) left for 3 picture") as stopped:
            Shoot(rig.recorder, rig.framebuffer, Journal.open(roll), codes, 3, FILMS["K25"]).run()
        assert stopped.value.missing == [0, 1, 2]
        assert rig.camera.roll is not None
        assert all(not frame.exposures for frame in rig.camera.roll.frames)


def test_spoiled_frames_that_use_up_the_roll_stop_with_one_next_step(
    tmp_path: Path, codes: np.ndarray
) -> None:
    """Two pictures on a roll of two frames, the first exposure interrupted:
    picture 1 goes on frame 2 and picture 2 has no frame left."""
    from recorder.exposure import OutOfFilm

    roll = tmp_path / "short"
    with simulated_rig(roll) as rig:
        camera = rig.camera
        assert camera is not None
        camera.load("K25", 2)
        expose, exposures = camera._expose, [0]

        def interrupt_the_first(scheduled: str | None) -> str:
            exposures[0] += 1
            return expose("sync_loss" if exposures[0] == 1 else scheduled)

        camera._expose = interrupt_the_first  # type: ignore[method-assign]
        with pytest.raises(OutOfFilm, match="ran out of film after frame 2") as stopped:
            Shoot(rig.recorder, rig.framebuffer, Journal.open(roll), codes, 2, FILMS["K25"]).run()
        assert stopped.value.missing == [1]
    assert Journal.open(roll).done_pictures() == {0: 2}


def test_shoot_command_line_resume(tmp_path: Path, cli: Cli) -> None:
    roll = tmp_path / "roll"
    scene = str(SCENES / "glass8.scn")
    result = cli("shoot", scene, "--roll", str(roll), "--sim-speed", "1e9", "--frames", "2")
    assert result.returncode == 0, result.stderr
    again = cli("shoot", scene, "--roll", str(roll), "--sim-speed", "1e9")
    assert again.returncode == 1 and "already holds a shoot: add --resume" in again.stderr
    resumed = cli("shoot", scene, "--roll", str(roll), "--sim-speed", "1e9", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert "picture 1 on frame 1, picture 2 on frame 2" in resumed.stdout
    check_roll(roll, 2)
    nothing = cli("shoot", scene, "--roll", str(tmp_path / "empty"), "--resume")
    assert nothing.returncode == 1 and "no shoot here to resume" in nothing.stderr
    assert "Traceback" not in nothing.stderr + again.stderr


def test_the_hardware_path_through_serial_ports(tmp_path: Path, codes: np.ndarray) -> None:
    """`--port` and `--framebuffer-port`: the same shoot against devices
    that are only serial ports to it (here simulators behind ptys)."""
    from devices.sim.fb8 import PtyServer
    from devices.sim.pty import PtyLink
    from recorder.rig import hardware_rig
    from recorder.sim.camera_back import SimulatedRecorder

    with PtyServer() as framebuffer:
        camera = PtyLink(
            lambda send: SimulatedRecorder(send, framebuffer.device, store=tmp_path / "film")
        )
        with camera, hardware_rig(camera.port, "fb8", framebuffer.port, None) as rig:
            rig.recorder.action_time_scale = 0.0
            Shoot(
                rig.recorder, rig.framebuffer, Journal.open(tmp_path), codes, 1, FILMS["K25"]
            ).run()
            assert camera.device.roll is not None
            assert camera.device.roll.frames[0].exposures == "RGB"


def test_a_crash_after_any_recorder_command_is_resumed(tmp_path: Path, codes: np.ndarray) -> None:
    """The process dies right after the recorder carried out its k-th
    command (before the job saw the reply), for every k of a two-picture
    shoot: the resume neither loses a picture nor exposes anything twice."""
    commands = None
    for crash_at in range(1, 200):
        roll = tmp_path / f"crash-{crash_at}"
        calls = [0]
        with simulated_rig(roll) as rig:
            send = rig.recorder._send

            def crashing(
                text: str, duration: float = 0.0, send=send, calls=calls, at=crash_at
            ) -> str:  # type: ignore[no-untyped-def]
                reply = send(text, duration)
                calls[0] += 1
                if calls[0] == at:
                    raise KeyboardInterrupt
                return reply

            rig.recorder._send = crashing  # type: ignore[method-assign]
            try:
                Shoot(
                    rig.recorder, rig.framebuffer, Journal.open(roll), codes, 2, FILMS["K25"]
                ).run()
                commands = calls[0]
            except KeyboardInterrupt:
                pass
        if commands is not None:
            break
        shoot(roll, codes, 2)
        check_roll(roll, 2)
    assert commands is not None and commands > 30


def test_a_journal_cut_short_by_a_crash(tmp_path: Path) -> None:
    from recorder.journal import JournalError

    journal = Journal.open(tmp_path)
    journal.add(event="shoot", pictures=1, film="K25", frame=1, exposures="", left=35)
    with (tmp_path / "journal.jsonl").open("a") as file:
        file.write('{"event": "begin", "pic')
    again = Journal.open(tmp_path)
    assert again.lines == 1 and again.frame_owner(1) is None
    again.add(event="begin", picture=0, frame=1)
    lines = (tmp_path / "journal.jsonl").read_text().splitlines()
    assert [json.loads(line)["event"] for line in lines] == ["shoot", "begin"]
    assert Journal.open(tmp_path).frame_owner(1) == 0
    (tmp_path / "journal.jsonl").write_text(lines[0] + "\nnot json\n" + lines[1] + "\n")
    with pytest.raises(JournalError, match=r"journal.jsonl:2: a damaged journal line"):
        Journal.open(tmp_path)
