"""`portray calibrate` on the simulator, and `portray shoot --profile` with
the profile it writes."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from portray.display import read_profile

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_calibrate_then_shoot_with_the_profile(tmp_path: Path, cli: Cli) -> None:
    profile = tmp_path / "recorder.json"
    result = cli("calibrate", "--recorder", "matrix3000", "-o", str(profile))
    assert result.returncode == 0, result.stderr
    assert "calibrated: ΔE00 mean" in result.stdout and "uncalibrated" in result.stdout
    assert result.stderr == ""
    fitted = read_profile(profile)
    assert fitted.table_size == 11 and not fitted.placeholder
    assert (tmp_path / "recorder.png").stat().st_size > 0
    assert "<svg" in (tmp_path / "recorder.html").read_text(encoding="utf-8")
    assert fitted.extra["calibration"]["photos"] == "simulated (not kept)"
    shot = cli(
        "shoot",
        str(SCENES / "glass8.scn"),
        "--profile",
        str(profile),
        "--roll",
        str(tmp_path / "roll"),
        "--sim-speed",
        "1e9",
    )
    assert shot.returncode == 0, shot.stderr
    assert (tmp_path / "roll" / "frame-001.png").exists()
    bad = cli("calibrate", "-o", str(tmp_path / "x.txt"))
    assert bad.returncode == 1 and "written as .json" in bad.stderr


def test_shoot_targets_on_the_simulated_recorder(tmp_path: Path, cli: Cli) -> None:
    from calibration.layout import load_session

    roll = tmp_path / "targets"
    result = cli("calibrate", "--shoot-targets", str(roll))
    assert result.returncode == 0, result.stderr
    layout = load_session(roll / "session.json")
    sheets = len(layout.sheets)
    assert f"sheet {sheets} on frame {sheets}" in result.stdout
    assert "1. the ColorChecker chart" in result.stdout
    assert "--photos DIR" in result.stdout
    assert sorted(p.name for p in roll.glob("target-sheet-*.png")) == [
        f"target-sheet-{n}.png" for n in range(1, sheets + 1)
    ]
    # Every sheet on its own frame, three exposures each.
    assert len(list(roll.glob("frame-*.png"))) == sheets
    again = cli("calibrate", "--shoot-targets", str(roll))
    assert again.returncode == 1 and "already holds a shoot" in again.stderr
    mixed = cli("calibrate", "--shoot-targets", str(roll), "-o", str(tmp_path / "p.json"))
    assert mixed.returncode == 1 and "--output goes with a later run" in mixed.stderr
    stray = cli("calibrate", "-o", str(tmp_path / "p.json"), "--port", "/dev/null")
    assert stray.returncode == 1 and "--port goes with --shoot-targets" in stray.stderr
    assert not (tmp_path / "p.json").exists()


def test_shoot_targets_through_the_8_bit_frame_buffer(tmp_path: Path, cli: Cli) -> None:
    from calibration.layout import load_session

    roll = tmp_path / "fb8"
    result = cli("calibrate", "--shoot-targets", str(roll), "--framebuffer", "fb8")
    assert result.returncode == 0, result.stderr
    layout = load_session(roll / "session.json")
    assert layout.framebuffer == "fb8"
    assert len(list(roll.glob("frame-*.png"))) == len(layout.sheets)
