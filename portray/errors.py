"""The errors portray reports to its users.

Every failure a user can cause (a malformed scene, a damaged ``.csd``, a
missing file) raises a subclass of :class:`PortrayError`; the command line
prints its message and exits with status 1, never with a traceback.
"""

from __future__ import annotations

from devices.errors import PortrayError

__all__ = ["CsdError", "PortrayError", "SceneError", "SettingsError"]


class SceneError(PortrayError, ValueError):
    """A scene description that cannot be compiled.

    Attributes
    ----------
    file, line, column
        Where the problem is; lines and columns count from 1.
    problem
        What was found and what was expected, without the location.
    included_from
        ``(file, line, column)`` of each include statement that led to
        ``file``, innermost first.

    Examples
    --------
    >>> import portray
    >>> try:
    ...     portray.loads("camera at (0, 0)")
    ... except portray.SceneError as error:
    ...     print(error.line, error.column)
    1 16
    """

    def __init__(
        self,
        message: str,
        *,
        file: str,
        line: int,
        column: int,
        problem: str,
        included_from: list[tuple[str, int, int]] | None = None,
    ) -> None:
        super().__init__(message)
        self.file = file
        self.line = line
        self.column = column
        self.problem = problem
        self.included_from = list(included_from or [])


class SettingsError(PortrayError, ValueError):
    """Render settings out of range (an image size, a depth, a thread count)."""


class CsdError(PortrayError, ValueError):
    """A compiled scene description (``.csd``) that cannot be read."""

    def __init__(self, message: str, *, file: str, line: int, problem: str) -> None:
        super().__init__(message)
        self.file = file
        self.line = line
        self.problem = problem
