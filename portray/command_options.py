"""What several ``portray`` subcommands share, each defined once: the
``argparse`` value types (a bad value is a usage error naming what was
expected) and the option groups (display, rig, quiet, scene, size, cluster).

The subcommands themselves are added by ``add_commands`` functions in the
packages that run them (see :mod:`portray.cli`).

Examples
--------
>>> positive_int("4"), non_negative_int("0"), table_entries("16"), baud_rate("38400")
(4, 0, 16, 38400)
>>> image_size("640X480"), non_negative_float("0.04"), integer("-3"), positive_float("0.5")
((640, 480), 0.04, -3, 0.5)
>>> positive_int("0")
Traceback (most recent call last):
argparse.ArgumentTypeError: expected a whole number of at least 1, not '0'
>>> non_negative_int("-1")
Traceback (most recent call last):
argparse.ArgumentTypeError: expected a whole number of at least 0, not '-1'
>>> integer("2.5")
Traceback (most recent call last):
argparse.ArgumentTypeError: expected a whole number, not '2.5'
>>> non_negative_float("inf")
Traceback (most recent call last):
argparse.ArgumentTypeError: expected a finite number of at least 0, not 'inf'
>>> positive_float("0")
Traceback (most recent call last):
argparse.ArgumentTypeError: expected a finite number above 0, not '0'
>>> image_size("0x10")
Traceback (most recent call last):
argparse.ArgumentTypeError: each side must be 1 to 65536 pixels, not '0x10'
>>> aa_depth("0")  # doctest: +ELLIPSIS
Traceback (most recent call last):
argparse.ArgumentTypeError: expected 1 to ... levels, not '0'
>>> table_entries("257")
Traceback (most recent call last):
argparse.ArgumentTypeError: a colour table has 1 to 256 entries, not '257'
>>> baud_rate("0")
Traceback (most recent call last):
argparse.ArgumentTypeError: a line rate is 1 to 4000000 baud, not '0'
"""

from __future__ import annotations

import argparse

from devices.framebuffer import FRAMEBUFFERS

MOST_BAUD = 4_000_000
"""The fastest line rate portray asks a serial port for (beyond what UARTs
and USB-serial adaptors offer)."""

RECORDERS = ("matrix3000",)
"""The film recorders portray drives, by the name the command line takes."""

MOST_PIXELS = 65536
"""The longest side of an image, in pixels."""


def integer(text: str) -> int:
    """An ``argparse`` type: a whole number."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None


def positive_int(text: str) -> int:
    """An ``argparse`` type: a whole number of at least 1."""
    return _within(text, 1, None, "expected a whole number of at least 1")


def non_negative_int(text: str) -> int:
    """An ``argparse`` type: a whole number of at least 0."""
    return _within(text, 0, None, "expected a whole number of at least 0")


def aa_depth(text: str) -> int:
    """An ``argparse`` type: levels of recursive anti-aliasing refinement,
    1 to :data:`portray.settings.MAX_AA_DEPTH`."""
    # The core's limit, read on use: --help loads no extension module.
    from portray._core import MAX_AA_DEPTH

    return _within(text, 1, MAX_AA_DEPTH, f"expected 1 to {MAX_AA_DEPTH} levels")


def table_entries(text: str) -> int:
    """An ``argparse`` type: the entries of a colour lookup table, 1 to 256."""
    return _within(text, 1, 256, "a colour table has 1 to 256 entries")


def baud_rate(text: str) -> int:
    """An ``argparse`` type: a serial line rate from 1 to :data:`MOST_BAUD`."""
    return _within(text, 1, MOST_BAUD, f"a line rate is 1 to {MOST_BAUD} baud")


def _within(text: str, least: int, most: int | None, refusal: str) -> int:
    value = integer(text)
    if value < least or (most is not None and value > most):
        raise argparse.ArgumentTypeError(f"{refusal}, not {text!r}")
    return value


def non_negative_float(text: str) -> float:
    """An ``argparse`` type: a finite number of at least 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None
    # ``not value >= 0`` also refuses NaN, which every comparison fails.
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number of at least 0, not {text!r}")
    return value


def positive_float(text: str) -> float:
    """An ``argparse`` type: a finite number above 0."""
    value = non_negative_float(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f"expected a finite number above 0, not {text!r}")
    return value


def image_size(text: str) -> tuple[int, int]:
    """An ``argparse`` type: an image size, ``WIDTHxHEIGHT``, each side 1 to
    :data:`MOST_PIXELS`."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(part.isdigit() for part in parts):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 512x512, not {text!r}")
    width, height = int(parts[0]), int(parts[1])
    if not (1 <= width <= MOST_PIXELS and 1 <= height <= MOST_PIXELS):
        raise argparse.ArgumentTypeError(
            f"each side must be 1 to {MOST_PIXELS} pixels, not {text!r}"
        )
    return width, height


def add_display_options(parser: argparse.ArgumentParser, *, source: bool) -> None:
    """Adds the ``display`` group: the profile the output's code values are
    for, how out-of-gamut and too-bright colours are mapped, and LIBIMG's
    run-length form; with ``source``, also ``--from-display``, the profile
    of an input picture's code values.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_display_options(parser, source=True)
    >>> options = parser.parse_args(["--display", "comtal-crt", "--gamut", "clip"])
    >>> options.display, options.from_display, options.gamut, options.highlights, options.rle
    ('comtal-crt', 'srgb', 'clip', 'desaturate', False)
    """
    group = parser.add_argument_group("display")
    group.add_argument(
        "--display",
        metavar="PROFILE",
        default=None,
        help="the display profile: srgb (default), comtal-crt, film-recorder, or a profile file",
    )
    if source:
        add_from_display_option(group)
    group.add_argument(
        "--gamut",
        choices=("desaturate", "clip"),
        default="desaturate",
        help="colours outside the primaries: toward white keeping hue (default), or clip",
    )
    group.add_argument(
        "--highlights",
        choices=("desaturate", "scale", "clip"),
        default="desaturate",
        help="colours brighter than white: burn toward white (default), scale down, or clip",
    )
    group.add_argument(
        "--rle", action="store_true", help="LIBIMG and .idx files in the run-length form"
    )


def add_from_display_option(parser: argparse._ActionsContainer) -> None:
    """Adds ``--from-display PROFILE``: the display profile that an input
    picture's code values are for (default srgb).

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_from_display_option(parser)
    >>> parser.parse_args([]).from_display
    'srgb'
    """
    parser.add_argument(
        "--from-display",
        metavar="PROFILE",
        default="srgb",
        help="the profile that the input's code values are for (default srgb)",
    )


def add_rig_options(
    parser: argparse.ArgumentParser, *, ports: argparse._ActionsContainer | None = None
) -> None:
    """Adds the options that pick a film-recording rig: ``--recorder`` and
    ``--framebuffer`` to ``parser``, and the real devices' ``--port``,
    ``--framebuffer-port`` and ``--framebuffer-usb`` to ``ports`` (an
    argument group of ``parser``; by default ``parser`` itself). Without
    ports the rig is the simulated one.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_rig_options(parser, ports=parser.add_argument_group("real hardware"))
    >>> options = parser.parse_args(["--framebuffer", "fb8", "--port", "/dev/ttyUSB0"])
    >>> options.recorder, options.framebuffer, options.port, options.framebuffer_port
    ('matrix3000', 'fb8', '/dev/ttyUSB0', None)
    """
    parser.add_argument("--recorder", choices=RECORDERS, default=RECORDERS[0])
    parser.add_argument(
        "--framebuffer",
        choices=FRAMEBUFFERS,
        default="comtal",
        help="the frame buffer that shows the recorder each picture (default comtal)",
    )
    where = parser if ports is None else ports
    where.add_argument("--port", metavar="URL", help="the recorder's serial port (real hardware)")
    where.add_argument("--framebuffer-port", metavar="URL", help="a real 8-bit frame buffer's port")
    where.add_argument("--framebuffer-usb", metavar="VID:PID", help="a real Comtal's USB ids")


def add_quiet_option(parser: argparse.ArgumentParser) -> None:
    """Adds ``-q``/``--quiet``: print nothing on success (errors and
    warnings still go to standard error).

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_quiet_option(parser)
    >>> parser.parse_args(["-q"]).quiet
    True
    """
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")


def add_scene_argument(parser: argparse.ArgumentParser) -> None:
    """Adds the positional ``scene``: a scene description or a compiled
    scene, as the renderer takes it.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_scene_argument(parser)
    >>> parser.parse_args(["scenes/glass8.scn"]).scene
    'scenes/glass8.scn'
    """
    parser.add_argument("scene", help="a scene description (.scn) or compiled scene (.csd)")


def add_size_option(parser: argparse.ArgumentParser) -> None:
    """Adds ``--size WxH``, the image size (default 512x512).

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_size_option(parser)
    >>> parser.parse_args(["--size", "64x48"]).size
    (64, 48)
    >>> parser.parse_args([]).size
    (512, 512)
    """
    parser.add_argument(
        "--size",
        type=image_size,
        default=(512, 512),
        metavar="WxH",
        help="image size (default 512x512)",
    )


def add_sampling_options(parser: argparse.ArgumentParser) -> None:
    """Adds the ``distributed effects`` group: ``--spp N``, the rays per
    pixel for depth of field, sized lights and glossy surfaces (``None``
    when not given: :data:`portray.settings.DEFAULT_SPP`, which the help
    names), ``--spp-error E``, adaptive sampling up to ``--spp``,
    ``--spp-lab-error D``, adaptive sampling by the pixel's colour, and
    ``--light-samples K``, light-sample splitting (``None`` when not given:
    one point a ray).

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_sampling_options(parser)
    >>> options = parser.parse_args(["--spp", "256", "--spp-error", "0.01"])
    >>> options.spp, options.spp_error
    (256, 0.01)
    >>> options = parser.parse_args([])
    >>> options.spp, options.spp_error, options.spp_lab_error
    (None, None, None)
    >>> parser.parse_args(["--spp-lab-error", "0.5"]).spp_lab_error
    0.5
    >>> parser.parse_args(["--light-samples", "4"]).light_samples
    4
    """
    # The default is RenderSettings's (portray.settings imports the core and
    # numpy, which parsing does not): tests/portray/test_distributed_render.py
    # checks that the help names it.
    group = parser.add_argument_group(
        "distributed effects",
        "for scenes with an aperture, sized lights or glossy surfaces (no effect on others)",
    )
    group.add_argument(
        "--spp",
        # At most the core's limit, which RenderSettings's check names.
        type=positive_int,
        default=None,
        metavar="N",
        help="rays per pixel (default 64); with --spp-error, the most a pixel takes",
    )
    group.add_argument(
        "--spp-error",
        type=positive_float,
        default=None,
        metavar="E",
        help="adaptive sampling: a pixel stops once the standard error of its luminance, "
        "relative to its mean, is below E (at least 16 rays, checked every 16)",
    )
    group.add_argument(
        "--spp-lab-error",
        type=positive_float,
        default=None,
        metavar="D",
        help="adaptive sampling by colour: a pixel stops once the standard error of its "
        "CIELAB colour against the scene white is below D ΔE*ab, and its luminance's below "
        "--spp-error when that is given too (at least 16 rays, checked every 16)",
    )
    group.add_argument(
        "--light-samples",
        # At most the core's limit, which RenderSettings's check names.
        type=positive_int,
        default=None,
        metavar="K",
        help="light-sample splitting: K points (and shadow rays) on each sized light at every "
        "hit, each worth 1/K (default 1); pays with --spp-lab-error, whose rays then go to "
        "edges rather than penumbrae",
    )


def add_time_options(
    parser: argparse.ArgumentParser,
    *,
    sequence: bool,
    frame_help: str = "the scene at frame N (default 1)",
) -> None:
    """Adds the ``time`` group: ``--frame N``, one frame of an animated
    scene (its help ``frame_help``; with ``sequence``, also ``--sequence
    FIRST-LAST``, frames to render, the two exclusive), and ``--frames
    F``, ``--rate R``, ``--shutter S`` in place of the scene's ``sequence``
    statement, and with ``sequence`` ``--time-samples K``, the time slices
    of motion blur. The values are checked against the scene by
    :mod:`portray.sequence`.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_time_options(parser, sequence=True)
    >>> options = parser.parse_args(["--sequence", "1-48", "--rate", "12"])
    >>> options.sequence, options.frame, options.frames, options.rate, options.shutter
    ('1-48', None, None, 12.0, None)
    >>> parser.parse_args(["--frame", "3", "--time-samples", "16"]).time_samples
    16
    """
    group = parser.add_argument_group(
        "time",
        'for scenes with a sequence statement (docs/scene-language.md, "Time"); frame k is '
        "the scene at t = (k - 1) / rate seconds",
    )
    which = group.add_mutually_exclusive_group() if sequence else group
    if sequence:
        which.add_argument(
            "--sequence",
            metavar="FIRST-LAST",
            help="render frames FIRST to LAST, each to its own file: the output name holds a "
            "printf-style frame number, e.g. -o out/frame-%%04d.exr",
        )
    which.add_argument(
        "--frame",
        type=integer,
        metavar="N",
        help=frame_help,
    )
    group.add_argument(
        "--frames", type=integer, metavar="F", help="the sequence's length, in place of the scene's"
    )
    group.add_argument(
        "--rate", type=_number, metavar="R", help="frames a second, in place of the scene's"
    )
    group.add_argument(
        "--shutter",
        type=_number,
        metavar="DEGREES",
        help="the shutter angle, 0 to 360, in place of the scene's (default 180): what moves "
        "while it is open blurs; 0 gives sharp frames",
    )
    if sequence:
        group.add_argument(
            "--time-samples",
            type=positive_int,
            metavar="K",
            help="motion blur: the shutter interval cut into K time slices, the scene compiled "
            "at each (default --spp, at most 64)",
        )


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None


def add_scheduler_option(parser: argparse.ArgumentParser, *, promise: str) -> None:
    """Adds ``--scheduler ADDRESS``, a Dask cluster to render on, and the
    certificate files of a TLS one (``--tls-ca-file``, ``--tls-cert``,
    ``--tls-key``, as Dask's own tools name them); the scheduler's help
    ends with ``promise``, what the subcommand guarantees of such a render.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_scheduler_option(parser, promise="the image is bit-identical")
    >>> options = parser.parse_args(["--scheduler", "tls://10.0.0.5:8786", "--tls-cert", "c.pem"])
    >>> options.scheduler, options.tls_ca_file, options.tls_cert, options.tls_key
    ('tls://10.0.0.5:8786', None, 'c.pem', None)
    """
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="render on a Dask cluster: tls://HOST:8786 (a running `dask scheduler`; or "
        "tcp://, unencrypted), or local[:N] to start N worker processes here (on 127.0.0.1, "
        f"with TLS); {promise}",
    )
    group = parser.add_argument_group(
        "TLS cluster",
        "this client's certificates for --scheduler tls://; by default Dask's configuration "
        "(distributed.comm.tls.*, or DASK_DISTRIBUTED__COMM__TLS__* variables)",
    )
    group.add_argument(
        "--tls-ca-file",
        metavar="FILE",
        help="the certificate of the authority that signed the cluster's certificates (PEM)",
    )
    group.add_argument("--tls-cert", metavar="FILE", help="this client's certificate (PEM)")
    group.add_argument(
        "--tls-key",
        metavar="FILE",
        help="this client's private key (PEM; default: in --tls-cert's file)",
    )
