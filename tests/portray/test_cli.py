"""The command line: help, version, exit codes, no tracebacks."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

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


def test_help_lists_subcommands_in_their_order(cli: Cli) -> None:
    lines = cli("--help").stdout.splitlines()
    listed = [line.split()[0] for line in lines if line.startswith("    ") and line[4] != " "]
    assert listed == [
        "compile",
        "render",
        "plan",
        "convert",
        "dither",
        "mclut",
        "display",
        "sim",
        "shoot",
        "calibrate",
    ]


def test_the_commands_entry_points_are_read_as_importlib_reads_them() -> None:
    from importlib.metadata import entry_points

    from portray.cli import COMMANDS_GROUP, COMMANDS_ORDER, _entry_points

    declared = {point.name: point.value for point in entry_points(group=COMMANDS_GROUP)}
    assert _entry_points(COMMANDS_GROUP) == declared
    assert set(declared) == set(COMMANDS_ORDER)


def test_an_entry_points_file_is_read_by_group(tmp_path: Path) -> None:
    from portray.cli import _entry_point_group

    path = tmp_path / "entry_points.txt"
    path.write_text(
        "[console_scripts]\nportray=portray.cli:main\n\n"
        "[portray.commands]\n# a comment\n shoot = recorder.cli:add_commands \n"
        "display=portray.device_commands:add_commands\n"
    )
    assert _entry_point_group(path, "portray.commands") == {
        "shoot": "recorder.cli:add_commands",
        "display": "portray.device_commands:add_commands",
    }
    assert _entry_point_group(path, "other") == {}
    assert _entry_point_group(tmp_path / "missing.txt", "portray.commands") == {}


@pytest.mark.parametrize(
    ("found", "message"),
    [
        (
            {"shoot": "no_such_module:add_commands"},
            "portray: error: the 'shoot' commands (no_such_module:add_commands) cannot be "
            "loaded: No module named 'no_such_module'; reinstall portray (pip install "
            "--force-reinstall portray, or maturin develop in a checkout)\n",
        ),
        (
            {"display": "portray.device_commands:no_such_function"},
            "portray: error: the 'display' commands (portray.device_commands:no_such_function) "
            "cannot be loaded: module 'portray.device_commands' has no attribute "
            "'no_such_function'; reinstall portray",
        ),
        (
            {},
            "portray: error: portray's installation declares no portray.commands entry points "
            "(it was installed before they were added?): reinstall portray",
        ),
    ],
)
def test_commands_that_cannot_be_loaded_are_one_error_line(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    found: dict[str, str],
    message: str,
) -> None:
    from portray import cli

    monkeypatch.setattr(cli, "_entry_points", lambda group: found)
    assert cli.run(["compile", "--help"]) == cli.EXIT_FAILED
    error = capsys.readouterr().err
    assert error.startswith(message) and error.count("\n") == 1


def test_an_installation_without_its_record_is_one_error_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from portray import cli

    monkeypatch.setattr("sys.path", [str(tmp_path)])
    assert cli.run(["--help"]) == cli.EXIT_FAILED
    assert capsys.readouterr().err == (
        "portray: error: portray's installation record is not on the Python path: reinstall "
        "portray (pip install --force-reinstall portray, or maturin develop in a checkout)\n"
    )


def test_the_parser_imports_no_heavy_library() -> None:
    # `portray --help` (and every command's parsing) starts fast: the
    # libraries that take tens of milliseconds to import are imported by the
    # work that needs them (docs/architecture.md).
    heavy = ["OpenImageIO", "colour", "cv2", "dask", "numpy", "scipy", "serial", "usb"]
    code = (
        "import sys\nfrom portray.cli import build_parser\nbuild_parser()\n"
        f"print(sorted(name for name in {heavy!r} if name in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-I", "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout == "[]\n"
