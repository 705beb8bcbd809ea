"""The exchange of one command and its reply, sent again while the line
loses or damages it: the one retry loop of every driver (Comtal, fb8,
Matrix 3000). What counts as a valid reply, and how to recover before
the next try, is each protocol's own; the counting, the log line and the
message when the device never answers are the same for all."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TypeVar

from devices.errors import Disconnected, NoValidReply, ProtocolError, TransportTimeout

T = TypeVar("T")

LINE_ERRORS = (TransportTimeout, ProtocolError, Disconnected)
"""What a lost, damaged or foreign reply raises: sending again may cure it."""


class Resend(Exception):
    """Raised by one try when its reply was wrong in a way that sending again
    may cure (a foreign echo, a bad CRC, a refusal of a damaged command);
    ``problem`` says how, for the log and the final message."""

    def __init__(self, problem: str) -> None:
        super().__init__(problem)
        self.problem = problem


def exchange_with_retries(
    send: Callable[[], T],
    who: str,
    what: str,
    retries: int,
    recover: Callable[[], None],
    log: logging.Logger,
    nobody: str = "the device is not answering",
) -> T:
    """``send()``'s result, trying it up to ``retries + 1`` times.

    A try that raises :class:`Resend` or one of :data:`LINE_ERRORS` is
    logged (``WHO: resending WHAT (problem)``, ``who`` being the driver and
    its port, e.g. ``fb8 /dev/ttyS0``) and, after
    ``recover()`` (resynchronise the line, reconnect), tried again; after
    the last, :class:`~devices.errors.NoValidReply` says that no valid reply
    came and ends with ``nobody``. Anything else ``send`` raises (a
    refusal) goes to the caller at once.

    Examples
    --------
    >>> import logging
    >>> replies = iter([Resend("a bad CRC"), "R"])
    >>> def send() -> str:
    ...     reply = next(replies)
    ...     if isinstance(reply, Exception):
    ...         raise reply
    ...     return reply
    >>> exchange_with_retries(send, "demo pipe", "V", 2, lambda: None, logging.getLogger("demo"))
    'R'
    """
    problem = ""
    for attempt in range(retries + 1):
        if attempt:
            log.info("%s: resending %s (%s)", who, what, problem)
            recover()
        try:
            return send()
        except Resend as error:
            problem = error.problem
        except LINE_ERRORS as error:
            problem = str(error) or type(error).__name__
    raise NoValidReply(
        f"{who}: no valid reply to {what} after {retries + 1} tries (last: {problem}); {nobody}"
    )


def send_in_halves(
    rows: int,
    columns: int,
    position: Callable[[int, int, int, int], None],
    transfer: Callable[[int, int, int, int, int], None],
    smallest: int,
    retries: int,
    who: str,
    what: str,
    log: logging.Logger,
) -> None:
    """Moves a rectangle of ``rows`` x ``columns`` pixels, halving any part
    that never gets through whole.

    On a line that damages or drops bytes at some rate, a long command fails
    nearly every time however often it is sent, where half of it would pass:
    so a part is first sent with ``position(top, left, rows, columns)`` (a
    short command: if the line does not carry even that, the
    :class:`~devices.errors.NoValidReply` goes to the caller at once), then
    ``transfer(top, left, rows, columns, tries)`` (the long one, tried
    ``tries`` times). A transfer that draws no valid reply is sent again as
    two halves (rows first, then columns), each tried twice while it could
    be halved again and ``retries + 1`` times once it is ``smallest`` pixels
    or fewer; the last failure goes to the caller. The parts go in order, so
    the device ends up with what one transfer of the whole would have left.

    Examples
    --------
    >>> import logging
    >>> sent = []
    >>> def transfer(top, left, rows, columns, tries):
    ...     if rows * columns > 4:
    ...         raise NoValidReply("too long for this line")
    ...     sent.append((top, left, rows, columns))
    >>> send_in_halves(2, 4, lambda *part: None, transfer, 1, 5, "demo", "PIXELS",
    ...                logging.getLogger("demo"))
    >>> sent
    [(0, 0, 1, 4), (1, 0, 1, 4)]
    """
    parts = [(0, 0, rows, columns)]
    while parts:
        top, left, height, width = parts.pop()
        splittable = height * width > smallest and height * width > 1
        position(top, left, height, width)
        try:
            transfer(top, left, height, width, min(retries, 1) + 1 if splittable else retries + 1)
            continue
        except NoValidReply:
            if not splittable:
                raise
        log.info(
            "%s: %s of %d pixels never got through whole; sending it in two halves",
            who,
            what,
            height * width,
        )
        if height > 1:
            half = height // 2
            first, second = (top, left, half, width), (top + half, left, height - half, width)
        else:
            half = width // 2
            first, second = (top, left, height, half), (top, left + half, height, width - half)
        parts += [second, first]
