"""Rendering frames of an animated scene: ``portray render --sequence`` and
``--frame`` with printf-style output names, ``--frames``/``--rate``/
``--shutter`` in place of the scene's ``sequence`` statement, every error
one ``portray: error:`` line before any work, ``portray compile --frame``
and its freshness rule, ``portray plan`` naming the animation, and
:func:`portray.sequence.render_sequence`, the one place a sequence is
rendered.

The command line runs in this process (:func:`portray.cli.run`), so that
the checkout's own code is what is tested."""

from __future__ import annotations

import itertools
import os
import re
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from portray import cli
from portray.errors import PortrayError
from portray.scene.loader import Sequence
from portray.sequence import frame_names, render_sequence, sequence_override
from portray.settings import RenderSettings

SCENE = (
    "sequence frames 3 rate 2\n"
    "camera at (0, 0, 1000)\n"
    "target at (0, 0, 0)\n"
    "light point intensity 1e6 white at (0, 1000, 1000)\n"
    "object is red sphere at (expr(200 * t), 0, 0) scale (200, 200, 200)\n"
)
TINY = ["--size", "16x12"]


@pytest.fixture
def roll(tmp_path: Path) -> Path:
    path = tmp_path / "roll.scn"
    path.write_text(SCENE)
    return path


def portray(capsys: pytest.CaptureFixture[str], *arguments: str | Path) -> tuple[int, str, str]:
    status = cli.run([str(argument) for argument in arguments])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def xyz(path: Path) -> np.ndarray:
    pixels = oiio.ImageBuf(str(path)).get_pixels(oiio.FLOAT)
    assert pixels is not None
    return pixels


def test_a_three_frame_sequence_lands_one_file_a_frame(
    roll: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pattern = tmp_path / "out" / "frame-%04d.exr"
    pattern.parent.mkdir()
    status, out, err = portray(
        capsys, "render", roll, "--sequence", "1-3", "--shutter", "0", "-o", pattern, *TINY
    )
    assert status == cli.EXIT_OK, err
    names = [tmp_path / "out" / f"frame-{k:04d}.exr" for k in (1, 2, 3)]
    assert sorted(pattern.parent.iterdir()) == names
    assert out.startswith(f"wrote {names[0]} ... {names[2]} (3 frames, XYZ, 16x12): ")
    assert err == ""
    frames = [xyz(name) for name in names]
    assert not np.array_equal(frames[0], frames[1]) and not np.array_equal(frames[1], frames[2])
    # Frame 2 with a closed shutter is the scene at t = 0.5 s: the same
    # picture as the still scene with the sphere where it is then, rendered
    # as ever; with the scene's shutter of 180 degrees it is blurred.
    still = tmp_path / "still.scn"
    still.write_text(SCENE.replace("expr(200 * t)", "100").replace("sequence frames 3 rate 2", ""))
    status, _, _ = portray(capsys, "render", still, "-o", tmp_path / "still.exr", *TINY)
    assert status == cli.EXIT_OK
    assert np.array_equal(frames[1], xyz(tmp_path / "still.exr"))
    status, _, err = portray(
        capsys, "render", roll, "--frame", "2", "-o", tmp_path / "blurred.exr", *TINY
    )
    assert status == cli.EXIT_OK, err
    assert not np.array_equal(frames[1], xyz(tmp_path / "blurred.exr"))
    opened = oiio.ImageInput.open(str(names[1]))
    assert opened is not None
    spec = opened.spec()
    assert spec.get_string_attribute("portray:frame") == "2"
    assert spec.get_string_attribute("portray:time") == "0.5 s"


def test_one_frame_is_that_frame(
    roll: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, _ = portray(
        capsys, "render", roll, "--frame", "3", "-o", tmp_path / "f%d.exr", *TINY
    )
    assert status == cli.EXIT_OK
    assert out.startswith(f"wrote {tmp_path / 'f3.exr'} (frame 3, XYZ, 16x12): ")
    status, _, _ = portray(
        capsys, "render", roll, "--sequence", "3-3", "-o", tmp_path / "s.exr", *TINY
    )
    assert status == cli.EXIT_OK
    assert np.array_equal(xyz(tmp_path / "f3.exr"), xyz(tmp_path / "s.exr"))
    # --rate 4: frame 3 is at t = 0.5 s, which is frame 2 at the scene's rate
    # of 2 (sharp: the shutter's interval is a rate's).
    sharp = ["--shutter", "0", *TINY]
    status, _, _ = portray(
        capsys, "render", roll, "--frame", "3", "--rate", "4", "-o", tmp_path / "r.exr", *sharp
    )
    assert status == cli.EXIT_OK
    status, _, _ = portray(
        capsys, "render", roll, "--frame", "2", "-o", tmp_path / "two.exr", *sharp
    )
    assert np.array_equal(xyz(tmp_path / "r.exr"), xyz(tmp_path / "two.exr"))


@pytest.mark.parametrize(
    ("options", "expected"),
    [
        (["--sequence", "3-1"], "--sequence 3-1: the range is reversed"),
        (["--sequence", "2-5"], "frame 4: the sequence has frames 1 to 3 (--frames gives"),
        (["--sequence", "0-2"], "--sequence 0-2: frames are numbered from 1"),
        (["--sequence", "a-b"], "--sequence a-b: expected FIRST-LAST"),
        (["--sequence", "1-9999999999999"], "a sequence has at most 1000000 frames"),
        (["--frame", "-1", "--frames", "4"], "frame -1: the sequence has frames 1 to 4"),
        (["--frame", "4"], "frame 4: the sequence has frames 1 to 3"),
        (["--frame", "0"], "frame 0: the sequence has frames 1 to 3"),
        (["--frame", "9", "--frames", "8"], "frame 9: the sequence has frames 1 to 8\n"),
        (["--frame", "2", "--rate", "-24"], "--rate -24: expected a number of frames a second"),
        (["--frame", "2", "--rate", "0"], "--rate 0: expected a number of frames a second"),
        (["--frame", "2", "--shutter", "361"], "--shutter 361: expected a shutter angle of 0"),
        (["--frame", "2", "--shutter", "-1"], "--shutter -1: expected a shutter angle of 0"),
        (["--frame", "2", "--frames", "0"], "--frames 0: expected 1 to 1000000 frames"),
        (["--sequence", "1-3", "-o", "{}/still.exr"], "3 frames need 3 names"),
        (["--sequence", "1-3", "-o", "{}/%d-%d.exr"], "more than one frame number field"),
        (["--sequence", "1-3", "-o", "{}/no/f%d.exr"], "f1.exr: cannot write: the folder"),
    ],
)
def test_each_wrong_time_is_one_error_line_before_any_work(
    roll: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    options: list[str],
    expected: str,
) -> None:
    if "-o" not in options:
        options = [*options, "-o", "{}/f%d.exr"]
    options = [option.format(tmp_path) for option in options]
    status, out, err = portray(capsys, "render", roll, *options, *TINY)
    assert status == cli.EXIT_FAILED and out == ""
    assert err.startswith("portray: error: ") and err.count("\n") == 1, err
    assert expected in err, err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["roll.scn"]


def test_every_output_is_checked_before_the_first_frame(
    roll: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "f3.exr").mkdir()  # the last frame's name is a folder
    status, _, err = portray(
        capsys, "render", roll, "--sequence", "1-3", "-o", tmp_path / "f%d.exr"
    )
    assert status == cli.EXIT_FAILED and "f3.exr" in err
    assert not (tmp_path / "f1.exr").exists()


def test_a_frame_out_of_range_at_any_time_is_found_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = tmp_path / "fade.scn"
    scene.write_text("sequence frames 5 rate 2\nfog expr(2 - t)\nobject is sphere at (0, 0, 0)")
    status, _, err = portray(
        capsys, "render", scene, "--sequence", "1-2", "-o", tmp_path / "%d.png"
    )
    assert status == cli.EXIT_FAILED
    assert "for the fog distance" in err and "(at frame 5, t = 2 s)" in err
    assert not (tmp_path / "1.png").exists()


def test_compile_writes_a_frame_csd_by_the_freshness_rule(
    roll: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    csd = roll.with_suffix(".0002.csd")
    status, out, _ = portray(capsys, "compile", roll, "--frame", "2")
    assert status == cli.EXIT_OK and out.startswith(f"wrote {csd}: 1 objects, 1 primitives")
    status, out, _ = portray(capsys, "compile", roll, "--frame", "2")
    assert out == f"{csd} is up to date; nothing to do\n"
    # Under the command line's sequence it is compiled, and the next compile
    # without one does not reuse that frame at another time.
    status, out, _ = portray(capsys, "compile", roll, "--frame", "2", "--rate", "1")
    assert "(the sequence was given)" in out or "the sequence was given" in out
    status, out, _ = portray(capsys, "compile", roll, "--frame", "2")
    assert f"{roll} is newer than" in out
    # A scene edited since is compiled again.
    os.utime(roll, ns=(csd.stat().st_mtime_ns + 10**9,) * 2)
    status, out, _ = portray(capsys, "compile", roll, "--frame", "2")
    assert "is newer than" in out
    status, _, err = portray(capsys, "compile", roll, "--rate", "2")
    assert status == cli.EXIT_USAGE and "give --frame N as well" in err


def test_plan_names_the_animation_and_only_then(
    roll: Path, scenes: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, _ = portray(capsys, "plan", roll, *TINY)
    assert status == cli.EXIT_OK
    assert out.startswith(
        "animated: 3 frames at 2 frames a second (1.5 s), shutter 180 degrees (1/4 s open)\n"
        "render plan (16x12):"
    )
    _, out, _ = portray(capsys, "plan", roll, "--frames", "48", "--rate", "24", *TINY)
    assert out.startswith("animated: 48 frames at 24 frames a second (2 s)")
    _, out, _ = portray(capsys, "plan", scenes / "glass8.scn", *TINY)
    assert out.startswith("render plan (16x12):")


def test_render_sequence_reports_progress_over_the_whole_sequence(
    roll: Path, tmp_path: Path
) -> None:
    reports: list[tuple[int, int]] = []
    done = render_sequence(
        roll,
        range(1, 4),
        tmp_path / "f-%02d.png",
        RenderSettings(width=16, height=12),
        lambda done, total: reports.append((done, total)),
    )
    assert [[path.name for path in paths] for paths in done.written] == [
        ["f-01.png"],
        ["f-02.png"],
        ["f-03.png"],
    ]
    assert done.frames == [1, 2, 3] and (done.width, done.height) == (16, 12)
    totals = {total for _, total in reports}
    assert len(totals) == 1 and reports[-1][0] == totals.pop()
    assert [d for d, _ in reports] == sorted(d for d, _ in reports)


def test_output_names_follow_printf() -> None:
    names = frame_names("a/%%-%05d.exr", [7, 12])
    assert [str(name) for name in names] == ["a/%-00007.exr", "a/%-00012.exr"]
    assert [str(name) for name in frame_names("x%d", [99, 100])] == ["x99", "x100"]
    assert [str(name) for name in frame_names("one.exr", [5])] == ["one.exr"]
    with pytest.raises(
        PortrayError, match=re.escape("e.g. one-%04d.exr for one-0005.exr, one-0006.exr")
    ):
        frame_names("one.exr", [5, 6])


def test_an_override_keeps_what_it_does_not_name(roll: Path) -> None:
    assert sequence_override(roll, shutter=0) == Sequence(3, 2.0, 0.0)
    assert sequence_override(roll, frames=10) == Sequence(10, 2.0, 180.0)
    still = roll.with_name("still.scn")
    still.write_text("object is sphere at (0, 0, 0)")
    assert sequence_override(still, frames=4) == Sequence(4, 24.0, 180.0)


def test_the_shipped_animation_moves_and_is_exposed_sanely(
    scenes: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = scenes / "animation.scn"
    _, out, _ = portray(capsys, "plan", scene, *TINY)
    assert out.startswith("animated: 48 frames at 24 frames a second (2 s), shutter 180")
    pattern = tmp_path / "a-%02d.exr"
    status, _, err = portray(
        capsys, "render", scene, "--sequence", "1-48", "-o", pattern, "--size", "32x24"
    )
    assert status == cli.EXIT_OK, err
    frames = [xyz(tmp_path / f"a-{k:02d}.exr") for k in (1, 24, 48)]
    for earlier, later in itertools.pairwise(frames):
        assert np.abs(earlier - later).mean() > 0.01
    for picture in frames:
        assert (picture[..., 1] > 1).mean() < 0.02  # few pixels above white
        assert 0.1 < picture[..., 1].mean() < 0.9


def test_a_sequence_on_a_cluster_is_the_same_pictures(
    roll: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    here, there = tmp_path / "here-%d.exr", tmp_path / "there-%d.exr"
    sharp = ["--shutter", "0", *TINY]
    status, _, err = portray(capsys, "render", roll, "--sequence", "2-3", "-o", here, *sharp)
    assert status == cli.EXIT_OK, err
    status, _, err = portray(
        capsys, "render", roll, "--sequence", "2-3", "-o", there, "--scheduler", "local:1", *sharp
    )
    assert status == cli.EXIT_OK, err
    for frame in (2, 3):
        alone = xyz(tmp_path / f"here-{frame}.exr").view(np.uint32)
        assert np.array_equal(alone, xyz(tmp_path / f"there-{frame}.exr").view(np.uint32))
    # Blurred frames are not rendered on a cluster yet: refused before any work.
    status, _, err = portray(
        capsys, "render", roll, "--frame", "2", "-o", tmp_path / "b.exr", "--scheduler", "local:1"
    )
    assert status != cli.EXIT_OK and not (tmp_path / "b.exr").exists()
    assert err.startswith("portray: error: ") and "--shutter 0" in err, err


def test_time_in_an_included_file_is_named_by_the_plan(tmp_path: Path) -> None:
    from portray.sequence import describe_animation

    (tmp_path / "moving.inc").write_text("object is sphere at (expr(100 * t), 0, 0)\n")
    scene = tmp_path / "shot.scn"
    scene.write_text('Include "moving.inc"\ncamera at (0, 0, 1000)\n')
    assert describe_animation(scene) == (
        "animated: 1 frame at 24 frames a second (0.0416667 s), shutter 180 degrees (1/48 s open)"
    )
    still = tmp_path / "still.scn"
    still.write_text("/* no SPLINE here */ object is sphere at (0, 0, 0)\n")
    assert describe_animation(still) is None
