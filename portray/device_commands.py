"""``portray display``: pictures onto frame buffers, real or simulated."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from devices.framebuffer import CHANNELS, FRAMEBUFFERS
from portray.command_options import add_from_display_option, add_quiet_option, baud_rate
from portray.errors import PortrayError

if TYPE_CHECKING:
    import numpy as np


def add_commands(commands: Any) -> None:
    """Adds ``display`` to the ``portray`` command line (the
    ``portray.commands`` entry point ``display``; see :mod:`portray.cli`)."""
    display = commands.add_parser(
        "display",
        help="load a picture into a frame buffer (real or simulated)",
        description=(
            "Load a picture into a frame buffer: the 24-bit Comtal Vision One/20 (USB) or an "
            "8-bit frame buffer with a colour lookup table (serial; the picture is reduced "
            "to 256 colours by median cut). Without --port or --usb the simulated device is "
            "used. The load is verified against the device's checksums before it is "
            "reported done. See docs/protocols/."
        ),
    )
    display.add_argument("image", help="the picture (any format portray convert reads)")
    display.add_argument("--framebuffer", choices=FRAMEBUFFERS, required=True)
    where = display.add_mutually_exclusive_group()
    where.add_argument("--port", metavar="URL", help="serial port or pyserial URL (fb8)")
    where.add_argument("--usb", metavar="VID:PID", help="USB vendor:product in hex (comtal)")
    display.add_argument(
        "--baud", type=baud_rate, default=38400, help="serial baud rate (default 38400)"
    )
    display.add_argument(
        "--channel",
        choices=CHANNELS,
        help="show only this channel, as a grey picture (what a film recorder exposes)",
    )
    display.add_argument(
        "--display", metavar="PROFILE", default="srgb", help="display profile for colour pictures"
    )
    add_from_display_option(display)
    display.add_argument(
        "--video",
        metavar="IMAGE",
        help="save the simulated device's video picture (simulation only)",
    )
    add_quiet_option(display)
    display.set_defaults(handler=run_display)


def _picture_codes(arguments: argparse.Namespace) -> np.ndarray:
    """The picture as 8-bit code values, padded with black to 512 x 512."""
    import numpy as np

    from portray.display import DisplayOptions, load_profile
    from portray.pictures import device_codes, read_picture

    picture = read_picture(Path(arguments.image), load_profile(arguments.from_display))
    codes = device_codes(picture, load_profile(arguments.display), DisplayOptions(), bits=8)
    height, width, _ = codes.shape
    if width > 512 or height > 512:
        raise PortrayError(
            f"{arguments.image}: {width}x{height} does not fit the frame buffer's 512x512 "
            "(render with --size 512x512)"
        )
    padded = np.zeros((512, 512, 3), dtype=np.uint8)
    padded[:height, :width] = codes
    return padded


def run_display(arguments: argparse.Namespace) -> int:
    from devices.comtal import ComtalDriver
    from devices.connection import open_framebuffer
    from devices.fb8 import Fb8Driver

    if arguments.framebuffer == "fb8" and arguments.usb:
        raise PortrayError("the 8-bit frame buffer is on a serial line: use --port, not --usb")
    if arguments.framebuffer == "comtal" and arguments.port:
        raise PortrayError("the Comtal is on USB: use --usb VID:PID, not --port")
    simulated = not (arguments.port or arguments.usb)
    if arguments.video is not None and not simulated:
        raise PortrayError("--video saves a simulated device's picture: leave out --port/--usb")
    if arguments.video is not None:
        check_video_name(arguments.video)
    codes = _picture_codes(arguments)
    started = time.perf_counter()
    with open_framebuffer(
        arguments.framebuffer,
        simulated=simulated,
        port=arguments.port,
        usb=arguments.usb,
        baud=arguments.baud,
    ) as connection:
        driver = connection.driver
        if arguments.channel:
            driver.show_channel_grey(codes, CHANNELS.index(arguments.channel))
            what = f"the {arguments.channel} channel as grey"
        elif isinstance(driver, ComtalDriver):
            driver.load_image(codes)
            what = "the picture"
        else:
            from portray.palette import median_cut

            assert isinstance(driver, Fb8Driver)
            indexed = median_cut(codes)
            driver.load_indexed(indexed.indices, indexed.table)
            what = f"the picture in {indexed.used} colours"
        name = driver.identify()
        if arguments.video and connection.device is not None:
            from portray.imageio import write_image

            write_image(Path(arguments.video), connection.device.video())
    if not arguments.quiet:
        device = "simulated " + name if simulated else name
        extra = f"; video saved to {arguments.video}" if arguments.video else ""
        print(
            f"loaded {what} into {device}, verified ({time.perf_counter() - started:.2f} s){extra}"
        )
    return 0


def check_video_name(video: str) -> None:
    """Before the load: the video picture's name and folder can take it."""
    from portray.atomic import check_writable
    from portray.imageio import check_image_name

    check_writable(video)
    check_image_name(Path(video))
