"""The ``portray`` command line.

Exit status: 0 on success, 1 when a job fails (bad scene, unreadable file),
2 for a usage error, 130 when interrupted. Errors are one clear message on
standard error, never a traceback (set ``PORTRAY_DEBUG=1`` to see one).

This module adds the picture commands (compile, render, plan, convert,
dither, mclut) itself. The packages above portray add theirs through the
``portray.commands`` entry points in pyproject.toml, so that portray never
imports them: each entry point names an ``add_commands(commands)`` function
that adds its subcommands to the ``argparse`` subparsers.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from portray.command_options import (
    aa_depth,
    add_display_options,
    add_quiet_option,
    add_sampling_options,
    add_scene_argument,
    add_scheduler_option,
    add_size_option,
    add_time_options,
    non_negative_float,
    non_negative_int,
    positive_int,
    table_entries,
)
from portray.errors import PortrayError

if TYPE_CHECKING:
    import numpy as np

    from portray.display import DeviceProfile, DisplayOptions
    from portray.progress import ProgressBar
    from portray.rendering import RenderSettings, StreamedRender

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

COMMANDS_GROUP = "portray.commands"
"""The entry-point group of the subcommands that other packages add."""

COMMANDS_ORDER = ("display", "sim", "shoot", "calibrate")
"""The order of the entry points in ``portray --help``, after this module's
commands; any other entry point follows, by name."""

_REINSTALL = (
    "reinstall portray (pip install --force-reinstall portray, or maturin develop in a checkout)"
)


class _UsageError(PortrayError):
    """A value the parser let through but the command cannot take: reported
    as ``portray COMMAND: error: ...`` with the usage exit status."""

    def __init__(self, command: str, message: str) -> None:
        super().__init__(message)
        self.command = command


def _version() -> str:
    from portray import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand: this module's, then the entry points'
    in :data:`COMMANDS_ORDER`. Raises :class:`PortrayError` when an entry
    point cannot be loaded (an installation to repair)."""
    parser = argparse.ArgumentParser(
        prog="portray",
        description=("PORTRAY: ray-traced image synthesis and film output, after Peachey (1984)."),
    )
    parser.add_argument("--version", action="version", version=f"portray {_version()}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add_commands in [
        _add_compile,
        _add_render,
        _add_plan,
        _add_convert,
        _add_dither,
        _add_mclut,
        *_entry_point_commands(),
    ]:
        add_commands(commands)
    return parser


def _add_compile(commands: Any) -> None:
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
        "--format",
        choices=("text", "binary"),
        help=(
            "the .csd's form (default: text up to 100,000 primitives, binary above); "
            "an up-to-date .csd in the other form is written again, so --format text "
            "shows a binary .csd as text"
        ),
    )
    add_time_options(
        compile_parser,
        sequence=False,
        frame_help="compile frame N of an animated scene, to NAME.NNNN.csd (or -o)",
    )
    add_quiet_option(compile_parser)
    compile_parser.set_defaults(handler=_compile)


def _add_render(commands: Any) -> None:
    render_parser = commands.add_parser(
        "render",
        help="ray-trace a scene into CIE XYZ (.exr), a picture for a display, or LIBIMG files",
        description=(
            "Ray-trace a scene (.scn, compiled first if needed, or .csd). An .exr output "
            "holds float CIE XYZ (OpenEXR chromaticities set for XYZ), or with --display the "
            "device's linear RGB; .png/.jpg (8-bit), .tif (16-bit) and a name without a "
            "suffix (LIBIMG thing.red, thing.grn, thing.blu) hold code values for the display "
            "profile (default srgb), through gamut mapping and transfer compensation."
        ),
    )
    add_scene_argument(render_parser)
    render_parser.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="IMAGE",
        help="the image to write: .exr, .png, .jpg, .tif, or NAME for LIBIMG NAME.red/.grn/.blu",
    )
    add_size_option(render_parser)
    spectral = render_parser.add_mutually_exclusive_group()
    spectral.add_argument(
        "--bands",
        type=positive_int,
        default=None,
        metavar="N",
        help="N equal spectral bands over 380-780 nm (8: the report's 50 nm bands)",
    )
    spectral.add_argument(
        "--samples",
        type=int,
        choices=(4, 6, 8),
        default=None,
        metavar="K",
        help="the optimised K-sample spectral rule: 4, 6 (the default) or 8",
    )
    sampling = render_parser.add_mutually_exclusive_group()
    sampling.add_argument(
        "--aa-threshold",
        type=non_negative_float,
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
        type=aa_depth,
        default=1,
        metavar="D",
        help="levels of recursive refinement (default 1: the report's 3x3 grid)",
    )
    add_sampling_options(render_parser)
    render_parser.add_argument(
        "--max-depth",
        type=non_negative_int,
        default=10,
        metavar="N",
        help="ray depth limit (default 10)",
    )
    render_parser.add_argument(
        "--depth-threshold",
        type=non_negative_float,
        default=1 / 512,
        metavar="W",
        help="adaptive depth control: skip rays that could contribute less than W (default 1/512)",
    )
    render_parser.add_argument(
        "--threads",
        type=non_negative_int,
        default=0,
        metavar="N",
        help="worker threads (default: all cores)",
    )
    add_scheduler_option(render_parser, promise="the image is bit-identical")
    render_parser.add_argument(
        "--unit",
        type=positive_int,
        default=None,
        metavar="PIXELS",
        help="with --scheduler: the side of a square work unit (default: strips as wide as "
        "the frame, of about half a million pixels, at least four for each worker)",
    )
    render_parser.add_argument(
        "--explain",
        action="store_true",
        help="print the render plan first and the work measured afterwards",
    )
    render_parser.add_argument(
        "--no-plan",
        action="store_true",
        help="do not apply the plan's whole-scene skips (one band for a grey scene)",
    )
    shortcuts = _core_shortcuts()
    render_parser.add_argument(
        "--without",
        action="append",
        default=[],
        choices=shortcuts,
        metavar="SHORTCUT",
        help="do the work a shortcut of the tracer leaves out, to time what it saves (repeat "
        "for several): " + ", ".join(shortcuts),
    )
    add_time_options(render_parser, sequence=True)
    add_display_options(render_parser, source=False)
    add_quiet_option(render_parser)
    render_parser.set_defaults(handler=_render)


def _add_plan(commands: Any) -> None:
    plan_parser = commands.add_parser(
        "plan",
        help="what a render of a scene needs and skips, and why",
        description=(
            "Analyse a scene and print the render plan: which rays and terms can contribute "
            "at all, what is skipped and why, and the estimated ray counts. `portray render "
            "--explain` prints it and the work measured afterwards."
        ),
    )
    add_scene_argument(plan_parser)
    add_size_option(plan_parser)
    plan_parser.add_argument("--no-aa", action="store_true", help="as portray render --no-aa")
    add_sampling_options(plan_parser)
    add_time_options(plan_parser, sequence=False)
    plan_parser.set_defaults(handler=_plan)


def _add_convert(commands: Any) -> None:
    convert_parser = commands.add_parser(
        "convert",
        help="convert a picture between formats and displays",
        description=(
            "Convert a picture: any image OpenImageIO reads, LIBIMG files (NAME or NAME.red) "
            "or an 8-bit indexed picture (NAME.idx), to .exr, .png, .jpg, .tif or LIBIMG. Float "
            "images are scene colour (XYZ, or linear RGB by their chromaticities); code values "
            "belong to --from-display. Colour goes through the --display pipeline."
        ),
    )
    convert_parser.add_argument("input", help="the picture to read")
    convert_parser.add_argument("output", help="the picture to write (its name picks the format)")
    add_display_options(convert_parser, source=True)
    add_quiet_option(convert_parser)
    convert_parser.set_defaults(handler=_convert)


def _add_dither(commands: Any) -> None:
    _add_palette_command(
        commands,
        "dither",
        "DITHER: the fixed 216-colour palette with clustered-dot dithering",
        diffusion_replaces="the ordered pattern",
        chooses_palette=False,
    )


def _add_mclut(commands: Any) -> None:
    _add_palette_command(
        commands,
        "mclut",
        "MCLUT: Heckbert's median-cut palette of 256 colours",
        diffusion_replaces="the nearest entry",
        chooses_palette=True,
    )


def _add_palette_command(
    commands: Any, name: str, summary: str, *, diffusion_replaces: str, chooses_palette: bool
) -> None:
    """A command that reduces a picture to an 8-bit index and colour table
    (with ``chooses_palette``, a table of ``--colors`` entries it picks)."""
    command = commands.add_parser(
        name,
        help=f"{summary}, for an 8-bit frame buffer",
        description=(
            f"{summary}. Writes NAME.idx (8-bit indices, a LIBIMG plane) and NAME.clut "
            "(256 RGB entries, 768 bytes), the form an 8-bit frame buffer with a colour "
            "lookup table loads."
        ),
    )
    command.add_argument("input", help="the picture to reduce (see portray convert)")
    command.add_argument(
        "-o",
        "--output",
        metavar="NAME",
        help="NAME.idx and NAME.clut (default: beside the input)",
    )
    command.add_argument(
        "--diffusion",
        action="store_true",
        help=f"Floyd-Steinberg error diffusion instead of {diffusion_replaces}",
    )
    if chooses_palette:
        command.add_argument(
            "--colors",
            type=table_entries,
            default=256,
            metavar="N",
            help="palette entries to choose (default 256)",
        )
    command.add_argument(
        "--preview", metavar="IMAGE", help="also write the picture as the frame buffer shows it"
    )
    add_display_options(command, source=True)
    add_quiet_option(command)
    command.set_defaults(handler=lambda arguments: _reduce(arguments, name))


def _entry_point_commands() -> list[Callable[[Any], None]]:
    """The ``add_commands`` function of each :data:`COMMANDS_GROUP` entry
    point, in :data:`COMMANDS_ORDER`."""
    found = _entry_points(COMMANDS_GROUP)
    if not found:
        raise PortrayError(
            f"portray's installation declares no {COMMANDS_GROUP} entry points (it was "
            f"installed before they were added?): {_REINSTALL}"
        )
    known = {name: rank for rank, name in enumerate(COMMANDS_ORDER)}
    ordered = sorted(found.items(), key=lambda item: (known.get(item[0], len(known)), item[0]))
    loaded: list[Callable[[Any], None]] = []
    for name, target in ordered:
        module, _, function = target.partition(":")
        try:
            add_commands = getattr(importlib.import_module(module), function)
        except (ImportError, AttributeError) as error:
            raise PortrayError(
                f"the {name!r} commands ({target}) cannot be loaded: {error}; {_REINSTALL}"
            ) from None
        loaded.append(add_commands)
    return loaded


def _entry_points(group: str) -> dict[str, str]:
    """Name -> ``module:function`` of the entry points in ``group`` that
    portray's installation record (``portray-*.dist-info``, the first on
    ``sys.path``) declares.

    Read here rather than through ``importlib.metadata``, whose import alone
    (email, csv, zipfile) costs some 20 ms: a third of ``portray --help``.
    """
    for folder in sys.path:
        try:
            names = os.listdir(folder or ".")
        except OSError:
            continue
        records = [n for n in names if n.endswith(".dist-info") and n.split("-")[0] == "portray"]
        if records:
            return _entry_point_group(Path(folder or ".", min(records), "entry_points.txt"), group)
    raise PortrayError(f"portray's installation record is not on the Python path: {_REINSTALL}")


def _entry_point_group(path: Path, group: str) -> dict[str, str]:
    """One group of an ``entry_points.txt`` (INI: ``[group]`` headings,
    then ``name = value`` lines)."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError:
        return {}
    entries: dict[str, str] = {}
    section = None
    for line in (line.strip() for line in lines):
        if line.startswith("["):
            section = line.strip("[]").strip()
        elif section == group and "=" in line and not line.startswith(("#", ";")):
            name, _, value = line.partition("=")
            entries[name.strip()] = value.strip()
    return entries


def _core_shortcuts() -> list[str]:
    from portray._core import SHORTCUTS

    return list(SHORTCUTS)


def _output_kind(output: Path, display: str | None) -> str:
    from portray.pictures import is_libimg_name, output_bits

    if is_libimg_name(output):
        return f"LIBIMG, {display or 'srgb'}"
    bits = output_bits(output)
    if bits == 0:
        return f"linear {display}" if display else "XYZ"
    return f"{bits}-bit {display or 'srgb'}"


def _output_named(command: str, name: str) -> Path:
    """The output ``name`` as a path, once its name and folder can take the
    picture; a name no picture can have is a usage error of ``command``."""
    from portray.pictures import check_output

    output = Path(name)
    _check_picture_name(command, output)
    check_output(name)
    return output


def _check_picture_name(command: str, output: Path) -> None:
    from portray.pictures import check_output_name

    try:
        check_output_name(output)
    except PortrayError as error:
        raise _UsageError(command, str(error)) from None


def _display_choice(arguments: argparse.Namespace) -> tuple[DeviceProfile, DisplayOptions]:
    from portray.display import DisplayOptions, load_profile

    profile = load_profile(arguments.display or "srgb")
    return profile, DisplayOptions(gamut=arguments.gamut, highlights=arguments.highlights)


def _render(arguments: argparse.Namespace) -> int:
    timed = _time_asked(arguments)
    # Before the render: a name or a folder that cannot take the picture
    # should cost the user nothing (a sequence's names: each frame's, below).
    output = Path(arguments.output) if timed else _output_named("render", arguments.output)
    profile, options = _display_choice(arguments)

    from portray import _core
    from portray.progress import ProgressBar
    from portray.rendering import DEFAULT_AA_THRESHOLD, RenderSettings, render_bands
    from portray.spectral import DEFAULT_SAMPLES, BandLayout, SampleLayout

    for value, limit, what in [
        (arguments.bands or 1, _core.MAX_BANDS, "bands"),
        (arguments.max_depth, _core.MAX_DEPTH, "--max-depth"),
        (arguments.threads, _core.MAX_THREADS, "--threads"),
    ]:
        if value > limit:
            raise _UsageError("render", f"{what} is at most {limit}, not {value}")
    threshold = (
        None
        if arguments.no_aa
        else (DEFAULT_AA_THRESHOLD if arguments.aa_threshold is None else arguments.aa_threshold)
    )
    settings = RenderSettings(
        width=arguments.size[0],
        height=arguments.size[1],
        bands=(
            BandLayout.equal(arguments.bands)
            if arguments.bands
            else SampleLayout.optimised(arguments.samples or DEFAULT_SAMPLES)
        ),
        aa_threshold=threshold,
        aa_depth=arguments.aa_depth,
        max_depth=arguments.max_depth,
        depth_threshold=arguments.depth_threshold,
        threads=arguments.threads,
        plan=not arguments.no_plan,
        without=tuple(arguments.without),
        **_sampling(arguments),
    )
    if timed or _animated(arguments.scene):
        # An animated scene's frame is rendered over its shutter interval.
        return _render_frames(arguments, settings, profile, options)
    if arguments.explain:
        from portray.compiler import compiled_scene
        from portray.plan import plan_for
        from portray.sequence import describe_animation

        compiled = compiled_scene(arguments.scene)
        animation = describe_animation(arguments.scene)
        if animation is not None:
            print(f"{animation}; rendering frame 1")
        print(plan_for(compiled, settings).describe())
    attributes = {
        "Software": f"portray {_version()}",
        "portray:scene": str(arguments.scene),
        "portray:settings": settings.describe(),
    }
    bar = ProgressBar(f"rendering {Path(arguments.scene).name}")
    try:
        # The picture goes to its file a band at a time as it is rendered
        # (docs/image-files.md, "From tiles to files").
        if arguments.scheduler is None:
            result: StreamedRender = render_bands(arguments.scene, settings, bar)
            written = _write_bands(arguments, output, result, bar, profile, options, attributes)
        else:
            result, written = _render_on_cluster(
                arguments, output, settings, bar, profile, options, attributes
            )
    finally:
        bar.close()
    if arguments.explain:
        from portray.plan import explain_counters

        print(explain_counters(result.counters, result.seconds))
    if not arguments.quiet:
        counters = result.counters
        names = output if len(written) == 1 else ", ".join(str(path) for path in written)
        print(
            f"wrote {names} ({_output_kind(output, arguments.display)}, "
            f"{settings.width}x{settings.height}): "
            f"{result.seconds:.3f} s, {counters['primary_rays']} primary rays, "
            f"{counters['refined_pixels']} pixels refined"
        )
    _warn_of_samples(result.counters)
    return EXIT_OK


def _warn_of_samples(counters: dict[str, int]) -> None:
    for name, fate in [
        ("saturated_samples", "were brighter than 32-bit floats hold and were saturated"),
        ("non_finite_samples", "were not finite (a light on a surface?) and were set to black"),
    ]:
        if counters.get(name, 0):
            print(f"portray: warning: {counters[name]} samples {fate}", file=sys.stderr)


def _animated(scene: str) -> bool:
    """Whether ``scene`` is a ``.scn`` with time in it (a ``sequence``
    statement or a function of time)."""
    from portray.sequence import describe_animation

    return describe_animation(scene) is not None


def _time_asked(arguments: argparse.Namespace) -> bool:
    """Whether the command names a frame, a sequence or their timing."""
    return any(
        getattr(arguments, name, None) is not None
        for name in ("sequence", "frame", "frames", "rate", "shutter")
    )


def _sequence_given(arguments: argparse.Namespace) -> Any:
    """The command line's ``--frames``/``--rate``/``--shutter`` made into
    the scene's sequence (:func:`portray.sequence.sequence_override`)."""
    from portray.sequence import sequence_override

    return sequence_override(
        arguments.scene, frames=arguments.frames, rate=arguments.rate, shutter=arguments.shutter
    )


def _render_frames(
    arguments: argparse.Namespace,
    settings: RenderSettings,
    profile: DeviceProfile,
    options: DisplayOptions,
) -> int:
    """``portray render`` of a frame (``--frame``) or a sequence of them
    (``--sequence``), through :func:`portray.sequence.render_sequence`."""
    from portray.progress import ProgressBar
    from portray.sequence import PictureForm, describe_animation, frame_range, render_sequence

    if arguments.sequence is not None:
        first, last = frame_range(arguments.sequence)
        frames = list(range(first, last + 1))
    else:
        frames = [1 if arguments.frame is None else arguments.frame]
    sequence = _sequence_given(arguments)
    if arguments.explain:
        from portray.plan import plan_for
        from portray.sequence import SceneFrames

        animation = describe_animation(arguments.scene, sequence)
        if animation is not None:
            print(animation)
        scene = SceneFrames(arguments.scene, sequence, check_all=False)
        print(plan_for(scene.frame(frames[0]), settings).describe())
    form = PictureForm(
        profile=profile,
        explicit_display=arguments.display is not None,
        options=options,
        run_length=arguments.rle,
        attributes={
            "Software": f"portray {_version()}",
            "portray:scene": str(arguments.scene),
            "portray:settings": settings.describe(),
        },
    )
    what = f"frame {frames[0]}" if len(frames) == 1 else f"{len(frames)} frames"
    bar = ProgressBar(f"rendering {Path(arguments.scene).name}, {what}")
    with contextlib.ExitStack() as stack:
        cluster = None
        if arguments.scheduler is not None:
            from portray.distributed import Cluster, TlsFiles
            from portray.sequence import check_sequence

            # The frames and names first: a cluster takes seconds to start.
            check_sequence(arguments.scene, frames, arguments.output, sequence, on_cluster=True)
            tls = TlsFiles(arguments.tls_ca_file, arguments.tls_cert, arguments.tls_key)
            cluster = stack.enter_context(Cluster(arguments.scheduler, tls=tls))
            if not arguments.quiet:
                print(cluster.describe(), file=sys.stderr)
        try:
            result = render_sequence(
                arguments.scene,
                frames,
                arguments.output,
                settings,
                bar,
                sequence=sequence,
                form=form,
                cluster=cluster,
                unit=arguments.unit,
            )
        finally:
            bar.close()
    if arguments.explain:
        from portray.plan import explain_counters

        print(explain_counters(result.counters, result.seconds))
    if not arguments.quiet:
        output = Path(arguments.output)
        files = [path for paths in result.written for path in paths]
        names = str(files[0]) if len(files) == 1 else f"{files[0]} ... {files[-1]}"
        if len(result.written) == 1 and len(files) > 1:
            names = ", ".join(str(path) for path in files)
        print(
            f"wrote {names} ({what}, {_output_kind(output, arguments.display)}, "
            f"{result.width}x{result.height}): "
            f"{result.seconds:.3f} s, {result.counters['primary_rays']} primary rays, "
            f"{result.counters['refined_pixels']} pixels refined"
        )
    _warn_of_samples(result.counters)
    return EXIT_OK


def _plan(arguments: argparse.Namespace) -> int:
    from portray.compiler import compiled_scene
    from portray.plan import plan_for
    from portray.settings import RenderSettings

    settings = RenderSettings(
        width=arguments.size[0],
        height=arguments.size[1],
        aa_threshold=None if arguments.no_aa else RenderSettings().aa_threshold,
        **_sampling(arguments),
    )
    if _time_asked(arguments):
        from portray.sequence import SceneFrames, describe_animation

        sequence = _sequence_given(arguments)
        animation = describe_animation(arguments.scene, sequence)
        if animation is not None:
            print(animation)
        frame = 1 if arguments.frame is None else arguments.frame
        frames = SceneFrames(arguments.scene, sequence, check_all=False)
        frames.check([frame])
        print(plan_for(frames.frame(frame), settings).describe())
        return EXIT_OK
    compiled = compiled_scene(arguments.scene)
    if Path(arguments.scene).suffix.lower() != ".csd":
        from portray.sequence import describe_animation

        animation = describe_animation(arguments.scene)
        if animation is not None:
            print(animation)
    print(plan_for(compiled, settings).describe())
    return EXIT_OK


def _sampling(arguments: argparse.Namespace) -> dict[str, Any]:
    """The distributed effects' settings asked for (``--spp``,
    ``--spp-error``, ``--spp-lab-error``, ``--light-samples``,
    ``--time-samples``): RenderSettings's defaults for what is not given."""
    given = {
        "spp": arguments.spp,
        "spp_error": arguments.spp_error,
        "spp_lab_error": arguments.spp_lab_error,
        "light_samples": arguments.light_samples,
        "time_samples": getattr(arguments, "time_samples", None),
    }
    return {name: value for name, value in given.items() if value is not None}


def _write_bands(
    arguments: argparse.Namespace,
    output: Path,
    render: StreamedRender,
    bar: ProgressBar,
    profile: DeviceProfile,
    options: DisplayOptions,
    attributes: dict[str, Any],
) -> list[Path]:
    """Writes the picture of ``render`` as its bands come (the bar closed
    after the last, before the writer's own messages)."""
    from portray.pictures import write_xyz_bands

    def bands() -> Iterator[np.ndarray]:
        yield from render
        bar.close()

    return write_xyz_bands(
        output,
        bands(),
        (render.width, render.height),
        render.white,
        profile,
        explicit_display=arguments.display is not None,
        options=options,
        run_length=arguments.rle,
        attributes=attributes,
    )


def _render_on_cluster(
    arguments: argparse.Namespace,
    output: Path,
    settings: RenderSettings,
    bar: ProgressBar,
    profile: DeviceProfile,
    options: DisplayOptions,
    attributes: dict[str, Any],
) -> tuple[StreamedRender, list[Path]]:
    from portray.compiler import compiled_scene
    from portray.distributed import Cluster, TlsFiles

    compiled = compiled_scene(arguments.scene)
    tls = TlsFiles(arguments.tls_ca_file, arguments.tls_cert, arguments.tls_key)
    with Cluster(arguments.scheduler, tls=tls) as cluster:
        if not arguments.quiet:
            print(cluster.describe(), file=sys.stderr)
        render = cluster.render_bands(compiled, settings, progress=bar, unit=arguments.unit)
        written = _write_bands(arguments, output, render, bar, profile, options, attributes)
    return render, written


def _convert(arguments: argparse.Namespace) -> int:
    from portray.display import load_profile
    from portray.picture_bands import open_picture, write_picture_bands

    output = _output_named("convert", arguments.output)
    profile, options = _display_choice(arguments)
    # Read and written a band at a time: the picture is never held whole.
    picture = open_picture(Path(arguments.input), load_profile(arguments.from_display))
    attributes = {
        key: value
        for key, value in (picture.first.attributes or {}).items()
        if key.startswith("portray:") and key != "portray:display"
    }
    attributes["Software"] = f"portray {_version()}"
    written = write_picture_bands(
        output,
        picture,
        profile,
        explicit_display=arguments.display is not None,
        options=options,
        run_length=arguments.rle,
        attributes=attributes,
    )
    if not arguments.quiet:
        names = ", ".join(str(path) for path in written)
        print(f"wrote {names} ({_output_kind(output, arguments.display)})")
    return EXIT_OK


def _reduce(arguments: argparse.Namespace, method: str) -> int:
    from portray.display import load_profile
    from portray.palette.reduce import reduce_picture
    from portray.picture_bands import open_picture

    source = Path(arguments.input)
    preview = Path(arguments.preview) if arguments.preview is not None else None
    if preview is not None:
        _check_picture_name(method, preview)
    name = _check_reduced_outputs(arguments, source)
    profile, options = _display_choice(arguments)
    picture = open_picture(source, load_profile(arguments.from_display))
    done = reduce_picture(
        picture,
        name,
        method,
        profile,
        options,
        colors=getattr(arguments, "colors", 256),
        diffusion=arguments.diffusion,
        run_length=arguments.rle,
        preview=preview,
    )
    if not arguments.quiet:
        print(
            f"wrote {', '.join(str(path) for path in done.written)} "
            f"({done.used} colours, {picture.width}x{picture.height}, {profile.name})"
        )
    return EXIT_OK


def _check_reduced_outputs(arguments: argparse.Namespace, source: Path) -> Path:
    """The NAME of NAME.idx and NAME.clut, once they and any preview can be
    written."""
    from portray.atomic import check_writable
    from portray.palette.indexed import checked_indexed_paths
    from portray.pictures import check_output

    # An empty -o or --preview is a name to refuse, not one left out.
    given = arguments.output is not None
    name = Path(arguments.output) if given else _beside(source)
    for path in checked_indexed_paths(arguments.output if given else name):
        check_writable(path)
    if arguments.preview is not None:
        check_output(arguments.preview)
    return name


def _beside(source: Path) -> Path:
    from portray.libimg import libimg_stem

    stem = libimg_stem(source)
    return stem.with_suffix("") if stem.suffix else stem


def _compile(arguments: argparse.Namespace) -> int:
    from portray.compiler import compile_scene

    if arguments.output is not None:
        from portray.atomic import check_name

        # As typed: "out/" names a folder, though Path("out/") is "out".
        check_name(arguments.output)
    if arguments.frame is None and _time_asked(arguments):
        raise _UsageError(
            "compile", "--frames, --rate and --shutter time a frame: give --frame N as well"
        )
    started = time.perf_counter()
    result = compile_scene(
        arguments.scene,
        arguments.output,
        force=arguments.force,
        form=arguments.format,
        frame=arguments.frame,
        sequence=None if arguments.frame is None else _sequence_given(arguments),
    )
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
    try:
        arguments = build_parser().parse_args(argv)
        _check_text(arguments)
        status: int = arguments.handler(arguments)
        return status
    except SystemExit as exit_request:
        # argparse's way out: a usage error, --help or --version.
        return exit_request.code if isinstance(exit_request.code, int) else EXIT_USAGE
    except _UsageError as error:
        print(f"portray {error.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except PortrayError as error:
        print(f"portray: error: {printable(str(error))}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("portray: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (``portray ... | head``): not portray's fault,
        # and the work itself is done or stopped cleanly.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_FAILED
    except OSError as error:
        # The file system's answer about a file the user named (a name too
        # long, a folder that vanished): the user's to mend, not a bug.
        if error.strerror is None or os.environ.get("PORTRAY_DEBUG"):
            return _internal_error(error)
        where = f"{printable(str(error.filename))}: " if error.filename is not None else ""
        print(f"portray: error: {where}{error.strerror}", file=sys.stderr)
        return EXIT_FAILED
    except Exception as error:
        return _internal_error(error)


def _internal_error(error: Exception) -> int:
    if os.environ.get("PORTRAY_DEBUG"):
        raise error
    print(
        f"portray: internal error: {type(error).__name__}: {printable(str(error))}\n"
        "This is a bug in portray; run again with PORTRAY_DEBUG=1 for a traceback "
        "and report it.",
        file=sys.stderr,
    )
    return EXIT_FAILED


def _check_text(arguments: argparse.Namespace) -> None:
    """Refuses an argument that is not UTF-8 (Python carries such bytes as
    lone surrogates, which no image or device library accepts)."""
    for name, value in vars(arguments).items():
        for text in value if isinstance(value, list) else [value]:
            if isinstance(text, str) and not _is_utf8(text):
                raise PortrayError(
                    f"the {name.replace('_', ' ')} {text!a}: not valid UTF-8 text; rename "
                    "the file or give the name in UTF-8"
                )


def _is_utf8(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


_LONG_WORD = re.compile(r"\S{240,}")


def printable(message: str) -> str:
    """``message`` on one line (its lines joined by spaces) with every other
    control or non-printing character escaped (``\\x1b``), so that a message
    quoting a damaged file or an odd name cannot clear or retitle the user's
    terminal.

    Examples
    --------
    >>> print(printable("found '\\x1b[2J', expected a number"))
    found '\\x1b[2J', expected a number
    >>> print(printable("no film\\nload a roll"))
    no film load a roll
    """
    # A name of thousands of characters is shown by its two ends.
    message = _LONG_WORD.sub(lambda m: f"{m[0][:60]}...{m[0][-60:]}", message)
    if message.isprintable():
        return message
    message = " ".join(line.strip() for line in message.split("\n") if line.strip())
    return "".join(
        character if character.isprintable() else repr(character)[1:-1] for character in message
    )


def main() -> None:
    """Console-script entry point."""
    # portray's own BLAS work is tiny; OpenBLAS's worker threads would only
    # spin after it and take cores from the renderer.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    # A file-size limit (ulimit -f) must be a write error that portray
    # reports, not SIGXFSZ's death with a half-written file. CPython ignores
    # the signal already; this keeps it so under any embedding.
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    sys.exit(run())
