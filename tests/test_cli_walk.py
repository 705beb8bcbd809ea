"""Every option of every subcommand, given bad values, is answered as a
user mistake: a clean exit, one ``portray: error:`` line at most, never a
traceback, an "internal error", a signal or a hang (tools/cli_walk.py
walks the parser; ``python tools/cli_walk.py`` runs every case)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

TOOL = Path(__file__).resolve().parent.parent / "tools" / "cli_walk.py"
# A seeded sample keeps CI's time in bounds (one case of every option, the
# rest at random); the tool runs all of them.
SAMPLE = 240
SEED = 18


def _walker() -> ModuleType:
    spec = importlib.util.spec_from_file_location("cli_walk", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["cli_walk"] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def walker() -> ModuleType:
    return _walker()


@pytest.fixture(scope="module")
def fixture_files(walker: ModuleType, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    files: dict[str, str] = walker.fixtures(tmp_path_factory.mktemp("cli-walk"))
    return files


def test_every_subcommand_has_a_working_base(
    walker: ModuleType, fixture_files: dict[str, str]
) -> None:
    for case in walker.base_cases():
        outcome = walker.run_case(case, fixture_files)
        long_running = case.command in walker.LONG_RUNNING and outcome.returncode is None
        assert outcome.returncode == 0 or long_running, (case.words, outcome.stderr)


def test_the_walk_reaches_every_option(walker: ModuleType) -> None:
    import argparse

    cases = walker.cases()
    walked = {(case.command, case.option) for case in cases}
    for command, parser in walker._commands(walker.build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._VersionAction):
                continue
            name = action.option_strings[-1] if action.option_strings else action.dest
            assert (command, name) in walked


def test_bad_option_values_are_user_errors(walker: ModuleType) -> None:
    outcomes = walker.walk(SAMPLE, SEED, jobs=2)
    wrong = [
        f"{' '.join(o.case.words)!r}: {o.verdict}: {o.stderr.strip()[-300:]}"
        for o in outcomes
        if o.verdict != "ok"
    ]
    assert not wrong, "\n".join(wrong)
