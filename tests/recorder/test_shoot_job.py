"""`recorder.shoot` from Python: the job `portray shoot` runs, with its
arguments given, its progress reported to a callback, nothing printed,
and the roll's summary returned."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

import recorder
from portray.errors import PortrayError

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_the_shoot_job_returns_the_roll_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    roll = tmp_path / "roll"
    stages: list[tuple[str, int, int]] = []

    def progress(stage: str, done: int, total: int) -> None:
        stages.append((stage, done, total))

    scene = SCENES / "glass8.scn"
    summary = recorder.shoot([scene], roll, frames=2, sim_speed=1e9, on_progress=progress)
    assert summary == {"pictures": {"0": 1, "1": 2}, "spoiled": []}
    assert json.loads((roll / "roll.json").read_text()) == summary
    assert (roll / "frame-002.png").exists() and (roll / "shoot.log").stat().st_size > 0
    assert capsys.readouterr() == ("", "")
    # The renders, then the exposures: three a frame, counted from 0.
    names = [stage for stage, _, _ in stages]
    rendering = names.count("rendering glass8.scn")
    assert rendering >= 2 and names[:rendering] == ["rendering glass8.scn"] * rendering
    exposing = [(done, total) for stage, done, total in stages if stage == "exposing 2 frame(s)"]
    assert exposing == [(done, 6) for done in range(7)]
    assert len(names) == rendering + len(exposing)
    # The log file is the shoot's, not left open on the library's loggers.
    for name in ("devices", "recorder"):
        assert not any(isinstance(h, logging.FileHandler) for h in logging.getLogger(name).handlers)
    with pytest.raises(PortrayError, match="already holds a shoot: add --resume"):
        recorder.shoot([scene], roll, sim_speed=1e9)
    # A resume of a finished roll shoots nothing more; the frames are the journal's.
    assert recorder.shoot([scene], roll, resume=True, sim_speed=1e9) == summary


def test_the_shoot_job_refuses_what_no_shoot_can_be(tmp_path: Path) -> None:
    scene = str(SCENES / "glass8.scn")
    with pytest.raises(TypeError, match="a list of scene files"):
        recorder.shoot(scene, tmp_path / "roll")
    with pytest.raises(PortrayError, match="no scenes to shoot"):
        recorder.shoot([], tmp_path / "roll")
    with pytest.raises(PortrayError, match="--frames 0: shoot each scene on 1 frame or more"):
        recorder.shoot([scene], tmp_path / "roll", frames=0)
    with pytest.raises(PortrayError, match="frame buffer 'vga': expected one of comtal, fb8"):
        recorder.shoot([scene], tmp_path / "roll", framebuffer="vga")
    assert not (tmp_path / "roll").exists()
