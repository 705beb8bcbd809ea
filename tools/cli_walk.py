"""Walks every option of every ``portray`` subcommand with bad values.

The options come from the argparse parser itself, so that a new option is
walked the day it is added. Each case is one valid, quick invocation of a
subcommand with one option (or positional argument) replaced by a hostile
value; it passes when portray answers as it promises to every user mistake:
a clean exit (0 for a value that is in fact fine, otherwise non-zero), no
death by a signal, no traceback, no "internal error", no hang, and at most
one ``portray: error:`` line.

``python tools/cli_walk.py`` runs every case and prints the counts that
bench/RESULTS.md records; ``--sample K --seed S`` runs K of them, one of
each option's and the rest chosen by the seed (the test suite's way),
``--jobs N`` runs N at a time.
"""

from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
SCENES = REPOSITORY / "scenes"

# Commands that serve until stopped, or run a long session: still running at
# the deadline with nothing wrong said is their answer to a good value (a bad
# one must be refused before the long work starts).
LONG_RUNNING = {("sim", "serve"): 4.0, ("calibrate",): 8.0}
DEADLINE = 60.0

NUMBERS = ["0", "-1", "nan", "inf", "-inf", "1e309", "99999999999999999999", "abc", "", "0x10"]
TEXTS = [
    "",
    " ",
    "-",
    "\x1b[2J\x07",
    "nonexistent/folder/x",
    "/dev/null",
    "/dev/full",
    "{directory}",
    "{garbage}",
    "x" * 5000,
    "bogus://x",
    "\udcff\udcfe",
]


@dataclass(frozen=True)
class Case:
    """One invocation: ``words``, whose ``{scene}``-style fields :func:`run_case` fills."""

    command: tuple[str, ...]
    option: str
    value: str
    words: tuple[str, ...]


@dataclass(frozen=True)
class Outcome:
    case: Case
    verdict: str  # "ok", or what went wrong
    returncode: int | None
    stderr: str


def build_parser() -> argparse.ArgumentParser:
    from portray.cli import build_parser as portray_parser

    return portray_parser()


def _commands(
    parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()
) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    subcommands = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subcommands:
        yield prefix, parser
    for action in subcommands:
        for name, sub in action.choices.items():
            yield from _commands(sub, (*prefix, name))


# A quick, valid invocation of each subcommand, its positional arguments
# apart from its options; every case changes one of them.
# {scene} and {out} are filled in the case's own folder.
BASE: dict[tuple[str, ...], tuple[list[str], list[str]]] = {
    ("compile",): (["{scene}"], ["-o", "{out}/x.csd"]),
    ("render",): (["{scene}"], ["-o", "{out}/x.png", "--size", "8x8"]),
    ("plan",): (["{scene}"], ["--size", "8x8"]),
    ("convert",): (["{exr}", "{out}/y.png"], []),
    ("dither",): (["{exr}"], ["-o", "{out}/d"]),
    ("mclut",): (["{exr}"], ["-o", "{out}/m"]),
    ("display",): (["{exr}"], ["--framebuffer", "fb8"]),
    ("sim", "serve"): (["fb8"], []),
    ("shoot",): (["{scene}"], ["--roll", "{out}/roll", "--sim-speed", "1000"]),
    ("calibrate",): ([], ["-o", "{out}/profile.json"]),
}


# Options that act only beside another, walked with it so that their bad
# values reach the code that checks them: a TLS client's files are read for
# a tls:// scheduler, before any connection (port 9, where none answers).
COMPANIONS = {
    option: ["--scheduler", "tls://127.0.0.1:9"]
    for option in ("--tls-ca-file", "--tls-cert", "--tls-key")
}


def _values(action: argparse.Action) -> list[str]:
    if action.choices is not None:
        return ["bogus", "", *[str(choice).upper() for choice in list(action.choices)[:1]]]
    if action.type is not None and action.type is not str:
        return NUMBERS
    return TEXTS


def _with_value(
    base: tuple[list[str], list[str]], action: argparse.Action, slot: int, value: str
) -> list[str]:
    positionals, options = list(base[0]), list(base[1])
    if not action.option_strings:
        positionals[slot] = value
    elif any(word in action.option_strings for word in options):
        index = next(i for i, word in enumerate(options) if word in action.option_strings)
        options[index + 1] = value
    else:
        options += [action.option_strings[-1], value]
    return [*positionals, *options]


def cases() -> list[Case]:
    """Every case, in a fixed order."""
    found = []
    for command, parser in _commands(build_parser()):
        base = BASE.get(command)
        if base is None:
            raise SystemExit(f"tools/cli_walk.py: no base invocation for {' '.join(command)}")
        slot = 0
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._VersionAction):
                continue
            if action.nargs == 0:
                # A flag: the hostile part is combining it with the base.
                flag = action.option_strings[-1]
                words = [*command, *base[0], *base[1], flag]
                found.append(Case(command, flag, "(flag)", tuple(words)))
                continue
            name = action.option_strings[-1] if action.option_strings else action.dest
            for value in _values(action):
                words = [
                    *command,
                    *_with_value(base, action, slot, value),
                    *COMPANIONS.get(name, []),
                ]
                found.append(Case(command, name, value, tuple(words)))
            if not action.option_strings:
                slot += 1
    return found


def base_cases() -> list[Case]:
    """The unchanged base invocations: each must succeed, or the walk
    would only be testing a broken base."""
    return [
        Case(command, "(none)", "(base)", (*command, *base[0], *base[1]))
        for command, base in BASE.items()
    ]


def _fill(word: str, folder: Path, fixtures: dict[str, str]) -> str:
    if "{" not in word:
        return word
    values = {**fixtures, "out": str(folder), "directory": str(folder)}
    for key, value in values.items():
        word = word.replace("{" + key + "}", value)
    return word


def fixtures(folder: Path) -> dict[str, str]:
    """The files the base invocations read, made once in ``folder``."""
    scene = folder / "scene.scn"
    scene.write_bytes((SCENES / "spotlit.scn").read_bytes())
    garbage = folder / "garbage"
    garbage.write_bytes(bytes(random.Random(7).randrange(256) for _ in range(512)))
    exr = folder / "picture.exr"
    subprocess.run(
        [*_portray(), "render", str(scene), "-o", str(exr), "--size", "8x8", "-q"],
        check=True,
        env=_environment(),
        stdin=subprocess.DEVNULL,
    )
    return {"scene": str(scene), "exr": str(exr), "garbage": str(garbage)}


def _portray() -> list[str]:
    return [sys.executable, "-I", "-m", "portray"]


def _environment() -> dict[str, str]:
    environment = dict(os.environ)
    environment["PYTHONDONTWRITEBYTECODE"] = "1"
    environment.pop("PORTRAY_DEBUG", None)
    return environment


def run_case(case: Case, fixture_files: dict[str, str]) -> Outcome:
    """Runs one case in a folder of its own and judges the answer."""
    with tempfile.TemporaryDirectory(prefix="cli-walk-") as name:
        folder = Path(name)
        words = [_fill(word, folder, fixture_files) for word in case.words]
        limit = LONG_RUNNING.get(case.command, DEADLINE)
        try:
            done = subprocess.run(
                [*_portray(), *words],
                capture_output=True,
                stdin=subprocess.DEVNULL,
                env=_environment(),
                cwd=folder,
                timeout=limit,
                check=False,
            )
        except subprocess.TimeoutExpired as expired:
            stderr = (expired.stderr or b"").decode("utf-8", "replace")
            serving = case.command in LONG_RUNNING and not _bad(stderr)
            return Outcome(case, "ok" if serving else f"hung for {limit:g} s", None, stderr)
        stderr = done.stderr.decode("utf-8", "replace")
        return Outcome(case, _verdict(done.returncode, stderr), done.returncode, stderr)


def _bad(stderr: str) -> bool:
    return "Traceback" in stderr or "internal error" in stderr


def _verdict(returncode: int, stderr: str) -> str:
    if returncode < 0:
        return f"died by signal {-returncode}"
    if "Traceback" in stderr:
        return "traceback"
    if "internal error" in stderr:
        return "internal error"
    errors = [line for line in stderr.splitlines() if line.startswith("portray: error:")]
    if len(errors) > 1:
        return "more than one error line"
    if returncode == 0 and errors:
        return "exit 0 with an error"
    if returncode != 0 and not errors and ": error:" not in stderr and returncode != 130:
        return f"exit {returncode} without an error line"
    if "\x1b" in stderr or "\x07" in stderr:
        return "raw control bytes in the message"
    return "ok"


def sampled(every: list[Case], count: int, chooser: random.Random) -> list[Case]:
    """``count`` cases (at least one of each option's), chosen by ``chooser``:
    every option is walked in every sampled run."""
    by_option: dict[tuple[tuple[str, ...], str], list[Case]] = {}
    for case in every:
        by_option.setdefault((case.command, case.option), []).append(case)
    chosen = [chooser.choice(options) for options in by_option.values()]
    rest = [case for case in every if case not in chosen]
    return chosen + chooser.sample(rest, max(0, min(count - len(chosen), len(rest))))


def walk(sample: int | None, seed: int, jobs: int) -> list[Outcome]:
    chosen = cases()
    if sample is not None and sample < len(chosen):
        chosen = sampled(chosen, sample, random.Random(seed))
    with tempfile.TemporaryDirectory(prefix="cli-walk-fixtures-") as name:
        files = fixtures(Path(name))
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            return list(pool.map(lambda case: run_case(case, files), chosen))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sample", type=int, default=None, help="run this many cases")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    arguments = parser.parse_args()
    outcomes = walk(arguments.sample, arguments.seed, arguments.jobs)
    verdicts = Counter(outcome.verdict for outcome in outcomes)
    for outcome in outcomes:
        if outcome.verdict != "ok":
            command = " ".join(outcome.case.command)
            last = outcome.stderr.strip().splitlines()[-1:] or [""]
            value = repr(outcome.case.value)
            value = value if len(value) < 40 else f"{value[:18]}...{value[-18:]}"
            errors = [line for line in outcome.stderr.splitlines() if "error" in line]
            said = (errors or last)[0][:200]
            print(f"{outcome.verdict}: {command} {outcome.case.option} {value}: {said}")
    print(f"{len(outcomes)} cases: " + ", ".join(f"{n} {v}" for v, n in verdicts.most_common()))
    sys.exit(0 if set(verdicts) <= {"ok"} else 1)


if __name__ == "__main__":
    main()
