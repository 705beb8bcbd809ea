"""The command line: help, version, exit codes, no tracebacks."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

import portray

if TYPE_CHECKING:
    from conftest import Cli

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_help_lists_subcommands(cli: Cli) -> None:
    result = cli("--help")
    assert result.returncode == 0
    assert "compile" in result.stdout


def test_every_subcommand_has_help(cli: Cli) -> None:
    from portray.cli import build_parser

    parser = build_parser()
    commands = next(
        action for action in parser._actions if action.__class__.__name__ == "_SubParsersAction"
    )
    for name in commands.choices:  # type: ignore[attr-defined]
        result = cli(name, "--help")
        assert result.returncode == 0, name
        assert result.stdout.startswith(f"usage: portray {name}")


def test_version(cli: Cli) -> None:
    result = cli("--version")
    assert (result.returncode, result.stdout) == (0, f"portray {portray.__version__}\n")


def test_usage_errors_exit_2(cli: Cli) -> None:
    assert cli().returncode == 2
    assert cli("frobnicate").returncode == 2
    result = cli("compile", "--no-such-option", "x.scn")
    assert result.returncode == 2 and "unrecognized arguments" in result.stderr


def test_compile_writes_beside_the_scene(tmp_path: Path, cli: Cli) -> None:
    shutil.copy(SCENES / "glass8.scn", tmp_path)
    result = cli("compile", "glass8.scn", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("wrote glass8.csd: 4 objects, 8 primitives")
    assert (tmp_path / "glass8.csd").read_text().startswith("V portray-csd 1\n")
    again = cli("compile", "glass8.scn", cwd=tmp_path)
    assert again.stdout == "glass8.csd is up to date; nothing to do\n"
    quiet = cli("compile", "-q", "-f", "glass8.scn", "-o", "other.csd", cwd=tmp_path)
    assert (quiet.returncode, quiet.stdout) == (0, "")
    assert (tmp_path / "other.csd").exists()


def test_unwritable_output_is_a_clear_error(tmp_path: Path, cli: Cli) -> None:
    result = cli(
        "compile", str(SCENES / "glass8.scn"), "-o", str(tmp_path / "no" / "dir" / "x.csd")
    )
    assert result.returncode == 1
    assert result.stderr.startswith("portray: error: ") and "cannot write" in result.stderr
    assert "Traceback" not in result.stderr
