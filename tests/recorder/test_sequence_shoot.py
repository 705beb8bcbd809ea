"""`portray shoot --camera-back 16mm --sequence` end to end: a 48-frame
sequence killed in the middle (SIGKILL: no clean-up at all) and resumed,
with every frame exposed once; a sequence that does not fit the magazine
refused with one line before anything is rendered; and frames rendered
ahead on a Dask cluster, a worker killed mid-sequence, still exposed in
order, each once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from recorder.journal import Journal
from recorder.sim.roll import Roll

if TYPE_CHECKING:
    from conftest import Cli

SCENE_TEXT = (
    "Camera at (0, 0, 1000)\nTarget at (0, 0, 0)\n"
    "Light point intensity 1e6 white at (0, 1000, 1000)\n"
    "Object is {colour} sphere at (0, 0, 0) scale (200, 200, 200)\n"
)


def scene(folder: Path, colour: str = "red") -> Path:
    path = folder / f"{colour}.scn"
    path.write_text(SCENE_TEXT.format(colour=colour))
    return path


def exposed_once(roll: Path, pictures: int) -> dict[int, int]:
    """Every picture on its own frame, in order; every frame that holds a
    picture exposed R, G, B once; every other exposed frame spoiled."""
    journal = Journal.open(roll)
    done = journal.done_pictures()
    assert sorted(done) == list(range(pictures)), done
    frames = [done[p] for p in range(pictures)]
    assert frames == sorted(set(frames))
    film = Roll.open(roll / "camera")
    assert film is not None
    spoiled = journal.spoiled_frames()
    for number, record in enumerate(film.frames, 1):
        if number in frames:
            assert record.exposures == "RGB" and not record.fogged, (number, record)
        elif record.exposures:
            assert number in spoiled, (number, record)
    return done


def test_a_48_frame_sequence_killed_in_the_middle_is_resumed(tmp_path: Path, cli: Cli) -> None:
    roll = tmp_path / "roll"
    argv = [str(scene(tmp_path)), "--camera-back", "16mm", "--sequence", "1-48"]
    argv += ["--roll", str(roll), "--sim-speed", "1e9"]
    process = subprocess.Popen(
        [sys.executable, "-I", "-m", "portray", "shoot", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    journal = roll / "journal.jsonl"
    deadline = time.monotonic() + 240
    # About frame 24 of 48: nine lines a frame.
    while time.monotonic() < deadline and process.poll() is None:
        if journal.exists() and journal.read_bytes().count(b"\n") >= 2 + 9 * 23 + 4:
            break
        time.sleep(0.01)
    assert process.poll() is None, "the shoot ended before the kill"
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=30)
    assert process.returncode == -signal.SIGKILL
    halfway = Journal.open(roll).done_count()
    assert 10 < halfway < 48, halfway
    resumed = cli("shoot", *argv, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    done = exposed_once(roll, 48)
    assert "48 picture(s) on frames" in resumed.stdout
    film = Roll.open(roll / "camera")
    assert film is not None
    assert sum(1 for record in film.frames if record.exposures == "RGB") == 48
    assert film.current + 1 == max(done.values()) + 1
    assert (roll / "projected.mkv").exists() and (roll / "film-strip.png").exists()


def _one_error_line(result: subprocess.CompletedProcess[str]) -> str:
    assert result.returncode == 1, (result.returncode, result.stderr)
    assert result.stderr.startswith("portray: error: ") and result.stderr.count("\n") == 1
    assert "Traceback" not in result.stderr
    return result.stderr


def test_a_sequence_that_does_not_fit_the_magazine_is_refused_before_any_work(
    tmp_path: Path, cli: Cli
) -> None:
    path = scene(tmp_path)
    roll = tmp_path / "roll"
    shoot = ["shoot", str(path), "--roll", str(roll)]
    message = _one_error_line(cli(*shoot, "--camera-back", "16mm", "--sequence", "1-4001"))
    assert "4001 frames do not fit on a 100 ft magazine" in message
    assert "(4000 frames)" in message and "--sequence 1-4000" in message
    assert "--magazine 400ft" in message
    message = _one_error_line(
        cli(*shoot, "--camera-back", "35mm", "--magazine", "400ft", "--sequence", "10-6410")
    )
    assert "6401 frames do not fit on a 400 ft magazine" in message and "(6400 frames)" in message
    assert "--sequence 10-6409" in message and "--magazine" not in message.split("another")[1]
    two = ["shoot", str(path), str(path), "--roll", str(roll)]
    for arguments, expected in (
        ([*shoot, "--magazine", "400ft"], "--magazine goes with an animation back"),
        ([*shoot, "--sequence", "1-3", "--frames", "2"], "--frames repeats a still picture"),
        ([*two, "--camera-back", "16mm", "--sequence", "1-3"], "the frames of one scene"),
    ):
        assert expected in _one_error_line(cli(*arguments))
    # Nothing rendered, nothing made.
    assert not roll.exists() and not path.with_suffix(".csd").exists()


def test_frames_rendered_ahead_on_a_cluster_with_a_worker_lost_are_exposed_in_order(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Three different scenes in turn stand for a scene that moves: frame f
    shows scene f % 3. A worker is killed while frames are rendered ahead;
    every frame is still exposed once, in order, with its own picture."""
    from devices.matrix3000.protocol import BACKS
    from portray.compiler import compiled_scene
    from portray.display import load_profile, xyz_to_device_codes
    from portray.distributed import Cluster
    from portray.rendering import RenderResult, RenderSettings
    from recorder import sequence
    from recorder.exposure import Shoot
    from recorder.films import FILMS
    from recorder.rig import simulated_rig

    scenes = [compiled_scene(scene(tmp_path, colour)) for colour in ("red", "green", "blue")]
    monkeypatch.setattr(sequence, "frame_picture", lambda _, frame: scenes[frame % 3])
    device = load_profile("film-recorder")

    def codes(result: RenderResult) -> np.ndarray:
        return xyz_to_device_codes(result.xyz, device, result.white, bits=8)

    pictures = 12
    roll = tmp_path / "roll"
    with Cluster("local:2") as cluster:
        victim = min(cluster.client.run(os.getpid).values())
        exposures = [0]

        def exposed() -> None:
            exposures[0] += 1
            if exposures[0] == 3 * 4:  # frame 4 done, frames 5-8 being rendered
                os.kill(victim, signal.SIGKILL)

        settings = RenderSettings(width=512, height=512)
        source = sequence.SequencePictures(scenes[0], 0, pictures, settings, codes, cluster)
        with source, simulated_rig(roll, camera_back="16mm") as rig:
            Shoot(
                rig.recorder,
                rig.framebuffer,
                Journal.open(roll),
                source,
                pictures,
                FILMS["V16"],
                on_exposure=exposed,
                back=BACKS["16mm"],
                magazine=100,
            ).run()
        assert victim not in cluster.client.run(os.getpid).values(), "the worker was lost"
    assert source.rendered == list(range(pictures)), "each frame rendered once, in order"
    done = exposed_once(roll, pictures)
    film = Roll.open(roll / "camera")
    assert film is not None
    latent = [film.latent(done[p] - 1).copy() for p in range(pictures)]
    for picture in range(pictures - 3):
        assert np.array_equal(latent[picture], latent[picture + 3])
        assert not np.array_equal(latent[picture], latent[picture + 1])


def test_stills_on_motion_picture_film(tmp_path: Path, cli: Cli) -> None:
    """Without --sequence an animation back shoots each scene as a still
    held for --frames frames (a title card), on a magazine, and the roll
    folder holds the film printed and projected rather than slides."""
    roll = tmp_path / "roll"
    scenes = [str(scene(tmp_path, "red")), str(scene(tmp_path, "blue"))]
    result = cli(
        "shoot", *scenes, "--camera-back", "35mm", "--frames", "3", "--roll", str(roll),
        "--sim-speed", "1e9",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "6 picture(s) on frames 1-6; developed film in" in result.stdout
    exposed_once(roll, 6)
    film = Roll.open(roll / "camera")
    assert film is not None and (film.film, film.length) == ("V35", 1600)
    assert (roll / "projected.mkv").exists() and not (roll / "frame-001.png").exists()
    latent = [film.latent(index).copy() for index in range(6)]
    assert np.array_equal(latent[0], latent[2]) and not np.array_equal(latent[2], latent[3])
