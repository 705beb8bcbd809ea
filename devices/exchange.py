"""The exchange of one command and its reply, sent again while the line
loses or damages it: the one retry loop of every driver (Comtal, fb8,
Matrix 3000). What counts as a valid reply, and how to recover before
the next try, is each protocol's own; the counting, the log line and the
message when the device never answers are the same for all."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TypeVar

from devices.errors import DeviceError, Disconnected, ProtocolError, TransportTimeout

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
    the last, :class:`~devices.errors.DeviceError` says that no valid reply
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
    raise DeviceError(
        f"{who}: no valid reply to {what} after {retries + 1} tries (last: {problem}); {nobody}"
    )
