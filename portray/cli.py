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

    render_parser = commands.add_parser(
        "render",
        help="ray-trace a scene into a CIE XYZ image (.exr) or an sRGB preview (.png)",
        description=(
            "Ray-trace a scene (.scn, compiled first if needed, or .csd). An .exr output "
            "holds float CIE XYZ (OpenEXR chromaticities set for XYZ); a .png output is an "
            "sRGB preview (Bradford adaptation from illuminant E to D65, clipped)."
        ),
    )
    render_parser.add_argument("scene", help="a scene description (.scn) or compiled scene (.csd)")
    render_parser.add_argument(
        "-o", "--output", required=True, metavar="IMAGE", help="the image to write: .exr or .png"
    )
    render_parser.add_argument(
        "--size", type=_size, default=(512, 512), metavar="WxH", help="image size (default 512x512)"
    )
    render_parser.add_argument(
        "--bands",
        type=_positive_int,
        default=8,
        metavar="N",
        help="equal spectral bands over 380-780 nm (default 8, the report's 50 nm bands)",
    )
    sampling = render_parser.add_mutually_exclusive_group()
    sampling.add_argument(
        "--aa-threshold",
        type=_non_negative_float,
        default=None,
        metavar="T",
        help="refine a pixel when a corner's X, Y or Z strays from the mean by more than T "
        "(default 0.04; white has Y = 1)",
    )
    sampling.add_argument(
        "--no-aa", action="store_true", help="no supersampling: one ray through each pixel centre"
    )
    render_parser.add_argument(
        "--aa-depth",
        type=_positive_int,
        default=1,
        metavar="D",
        help="levels of recursive refinement (default 1: the report's 3x3 grid)",
    )
    render_parser.add_argument(
        "--max-depth",
        type=_non_negative_int,
        default=10,
        metavar="N",
        help="ray depth limit (default 10)",
    )
    render_parser.add_argument(
        "--depth-threshold",
        type=_non_negative_float,
        default=1 / 512,
        metavar="W",
        help="adaptive depth control: skip rays that could contribute less than W (default 1/512)",
    )
    render_parser.add_argument(
        "--threads",
        type=_non_negative_int,
        default=0,
        metavar="N",
        help="worker threads (default: all cores)",
    )
    render_parser.add_argument(
        "-q", "--quiet", action="store_true", help="print nothing on success"
    )
    render_parser.set_defaults(handler=_render)
    return parser


def _positive_int(text: str) -> int:
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, not {text!r}")
    return value


def _non_negative_int(text: str) -> int:
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 0, not {text!r}")
    return value


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None


def _non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number of at least 0, not {text!r}")
    return value


def _size(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(part.isdigit() for part in parts):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 512x512, not {text!r}")
    width, height = int(parts[0]), int(parts[1])
    if not (1 <= width <= 65536 and 1 <= height <= 65536):
        raise argparse.ArgumentTypeError(f"each side must be 1 to 65536 pixels, not {text!r}")
    return width, height


OUTPUT_KINDS = {".exr": "XYZ", ".png": "sRGB preview"}


def _render(arguments: argparse.Namespace) -> int:
    from pathlib import Path

    output = Path(arguments.output)
    if output.suffix.lower() not in OUTPUT_KINDS:
        print(
            f"portray render: error: cannot write {output.name!r}: expected an output ending in "
            + " or ".join(OUTPUT_KINDS),
            file=sys.stderr,
        )
        return EXIT_USAGE

    from portray import _core
    from portray.imageio import write_image, write_xyz_exr
    from portray.preview import srgb_preview
    from portray.progress import ProgressBar
    from portray.rendering import DEFAULT_AA_THRESHOLD, RenderSettings, render
    from portray.spectral import BandLayout

    for value, limit, what in [
        (arguments.bands, _core.MAX_BANDS, "bands"),
        (arguments.max_depth, _core.MAX_DEPTH, "--max-depth"),
        (arguments.threads, _core.MAX_THREADS, "--threads"),
    ]:
        if value > limit:
            print(f"portray render: error: {what} is at most {limit}, not {value}", file=sys.stderr)
            return EXIT_USAGE
    threshold = (
        None
        if arguments.no_aa
        else (DEFAULT_AA_THRESHOLD if arguments.aa_threshold is None else arguments.aa_threshold)
    )
    settings = RenderSettings(
        width=arguments.size[0],
        height=arguments.size[1],
        bands=BandLayout.equal(arguments.bands),
        aa_threshold=threshold,
        aa_depth=arguments.aa_depth,
        max_depth=arguments.max_depth,
        depth_threshold=arguments.depth_threshold,
        threads=arguments.threads,
    )
    bar = ProgressBar(f"rendering {Path(arguments.scene).name}")
    try:
        result = render(arguments.scene, settings, progress=bar)
    finally:
        bar.close()
    attributes = {
        "Software": f"portray {_version()}",
        "portray:scene": str(arguments.scene),
        "portray:settings": settings.describe(),
    }
    if output.suffix.lower() == ".exr":
        write_xyz_exr(output, result.xyz, attributes)
    else:
        write_image(output, srgb_preview(result.xyz, result.white), attributes)
    if not arguments.quiet:
        counters = result.counters
        print(
            f"wrote {output} ({OUTPUT_KINDS[output.suffix.lower()]}, "
            f"{settings.width}x{settings.height}): "
            f"{result.seconds:.2f} s, {counters['primary_rays']} primary rays, "
            f"{counters['refined_pixels']} pixels refined"
        )
    return EXIT_OK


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
    # portray's own BLAS work is tiny; OpenBLAS's worker threads would only
    # spin after it and take cores from the renderer.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sys.exit(run())
