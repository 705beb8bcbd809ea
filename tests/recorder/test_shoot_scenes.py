"""A roll of several scenes, one picture each, rendered in process or on a
local Dask cluster: the same slides either way, and the journal knows the
scenes when the shoot is resumed."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_a_roll_of_scenes_is_the_same_rendered_on_a_cluster(tmp_path: Path, cli: Cli) -> None:
    scenes = [str(SCENES / "glass8.scn"), str(SCENES / "spotlit.scn")]
    rolls = {"here": tmp_path / "here", "cluster": tmp_path / "cluster"}
    for name, roll in rolls.items():
        extra = ("--scheduler", "local:2") if name == "cluster" else ()
        result = cli("shoot", *scenes, "--roll", str(roll), "--sim-speed", "1e9", *extra)
        assert result.returncode == 0, result.stderr
        assert "picture 1 on frame 1, picture 2 on frame 2" in result.stdout
    for frame in ("frame-001.png", "frame-002.png"):
        assert (rolls["here"] / frame).read_bytes() == (rolls["cluster"] / frame).read_bytes()
    assert (rolls["here"] / "frame-001.png").read_bytes() != (
        rolls["here"] / "frame-002.png"
    ).read_bytes()
    header = json.loads((rolls["here"] / "journal.jsonl").read_text().splitlines()[0])
    assert header["scenes"] == scenes and header["pictures"] == 2
    # Resuming names the same scenes; others are refused.
    again = cli("shoot", *scenes, "--roll", str(rolls["here"]), "--resume", "--sim-speed", "1e9")
    assert again.returncode == 0, again.stderr
    other = cli("shoot", scenes[0], "--roll", str(rolls["here"]), "--resume")
    assert other.returncode == 1 and "this roll holds a shoot of" in other.stderr
