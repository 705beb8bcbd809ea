"""Checking the files a user names before they are read.

A name can be empty, too long, not UTF-8 (the image and device libraries
take only UTF-8), a folder, or a device that never ends (``/dev/zero``,
``/dev/full``); each is refused here with one message naming the file,
rather than failing deep in a library or reading without end.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from portray.errors import PortrayError

MOST_TEXT_BYTES = 64 << 20
"""The largest text input read whole (a profile, a session file): far
above any that portray writes, far below what would strain memory."""


def checked_name(path: str | os.PathLike[str], what: str) -> Path:
    """``path`` as a :class:`~pathlib.Path`, or an error if it cannot name a
    file: empty, ``.``/``..`` alone, or not UTF-8.

    Examples
    --------
    >>> checked_name("glass8.exr", "a picture")
    PosixPath('glass8.exr')
    >>> checked_name("", "a picture")
    Traceback (most recent call last):
    ...
    devices.errors.PortrayError: '': expected the name of a picture
    """
    text = os.fspath(path)
    if text == "" or Path(text).name in ("", ".", ".."):
        raise PortrayError(f"{text!r}: expected the name of {what}")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise PortrayError(f"{text!r}: the file name is not valid UTF-8; rename the file") from None
    return Path(text)


def checked_input(path: str | os.PathLike[str], what: str) -> Path:
    """``path`` checked as :func:`checked_name`, and found to be a regular
    file (through symbolic links) that can be read."""
    name = checked_name(path, what)
    try:
        mode = os.stat(name).st_mode
    except FileNotFoundError:
        raise PortrayError(f"{name}: no such file") from None
    except OSError as error:
        raise PortrayError(f"{name}: cannot read {what}: {error.strerror}") from None
    if stat.S_ISDIR(mode):
        raise PortrayError(f"{name}: cannot read {what}: it is a folder, not a file")
    if not stat.S_ISREG(mode):
        raise PortrayError(f"{name}: cannot read {what}: it is a device or other special file")
    return name


def read_input_text(path: str | os.PathLike[str], what: str) -> str:
    """The UTF-8 text of a checked input of at most :data:`MOST_TEXT_BYTES`."""
    name = checked_input(path, what)
    try:
        with open(name, "rb") as file:
            data = file.read(MOST_TEXT_BYTES + 1)
    except OSError as error:
        raise PortrayError(f"{name}: cannot read {what}: {error.strerror}") from None
    if len(data) > MOST_TEXT_BYTES:
        raise PortrayError(
            f"{name}: cannot read {what}: it is larger than {MOST_TEXT_BYTES >> 20} MiB"
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise PortrayError(
            f"{name}: cannot read {what}: not UTF-8 text (byte {error.start})"
        ) from None
