"""The ``portray`` command line.

Exit status: 0 on success, 1 when a job fails (bad scene, unreadable file),
2 for a usage error, 130 when interrupted. Errors are one clear message on
standard error, never a traceback (set ``PORTRAY_DEBUG=1`` to see one).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def _version() -> str:
    from portray import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="portray",
        description=("PORTRAY: ray-traced image synthesis and film output, after Peachey (1984)."),
    )
    parser.add_argument("--version", action="version", version=f"portray {_version()}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    compile_parser = commands.add_parser(
        "compile",
        help="compile a scene description (.scn) to a compiled scene (.csd)",
        description=(
            "Compile a scene description (.scn) into the compiled scene description "
            "(.csd) that the renderer reads. The .csd is rewritten only when it is "
            "missing or older than the .scn or any file the .scn includes."
        ),
    )
    compile_parser.add_argument("scene", help="the scene description, e.g. scenes/glass8.scn")
    compile_parser.add_argument(
        "-o", "--output", metavar="CSD", help="where to write (default: beside the scene, .csd)"
    )
    compile_parser.add_argument(
        "-f", "--force", action="store_true", help="compile even if the .csd is up to date"
    )
    compile_parser.add_argument(
        "-q", "--quiet", action="store_true", help="print nothing on success"
    )
    compile_parser.set_defaults(handler=_compile)
    return parser


def _compile(arguments: argparse.Namespace) -> int:
    from portray.compiler import compile_scene

    started = time.perf_counter()
    result = compile_scene(arguments.scene, arguments.output, force=arguments.force)
    if not arguments.quiet:
        if result.compiled:
            elapsed = time.perf_counter() - started
            print(
                f"wrote {result.csd}: {result.objects} objects, {result.primitives} primitives "
                f"({elapsed:.3f} s; {result.reason})"
            )
        else:
            print(f"{result.reason}; nothing to do")
    return EXIT_OK


def run(argv: Sequence[str] | None = None) -> int:
    """Runs the command line and returns the exit status."""
    parser = build_parser()
    try:
        arguments = parser.parse_args(argv)
    except SystemExit as exit_request:
        return exit_request.code if isinstance(exit_request.code, int) else EXIT_USAGE
    from portray.errors import PortrayError

    try:
        status: int = arguments.handler(arguments)
        return status
    except PortrayError as error:
        print(f"portray: error: {error}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("portray: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:
        if os.environ.get("PORTRAY_DEBUG"):
            raise
        print(
            f"portray: internal error: {type(error).__name__}: {error}\n"
            "This is a bug in portray; run again with PORTRAY_DEBUG=1 for a traceback "
            "and report it.",
            file=sys.stderr,
        )
        return EXIT_FAILED


def main() -> None:
    """Console-script entry point."""
    sys.exit(run())
