"""The finished pictures of a shoot and the frames that hold them, kept as
runs (consecutive pictures on consecutive frames), so that a sequence of
thousands of frames is a handful of numbers: what the journal's
checkpoints write, and what a resume reads back without replaying every
frame (docs/shoot.md)."""

from __future__ import annotations

import bisect
from collections.abc import Iterator
from dataclasses import dataclass, field


@dataclass
class Finished:
    """Pictures finished in increasing order of picture and of frame (a
    shoot shoots its pictures in order, each on a later frame), as runs
    ``[first picture, first frame, count]``.

    Examples
    --------
    >>> done = Finished()
    >>> for picture, frame in [(0, 1), (1, 2), (2, 4), (3, 5)]:
    ...     done.add(picture, frame)
    >>> done.runs, len(done), done.frame_of(2), done.frame_of(7)
    ([[0, 1, 2], [2, 4, 2]], 4, 4, None)
    >>> done.next_missing(0, 6), done.holds(5), done.remove_frame(5), done.holds(5)
    (4, True, True, False)
    """

    runs: list[list[int]] = field(default_factory=list)
    count: int = 0

    @classmethod
    def from_runs(cls, runs: list[list[int]]) -> Finished:
        """Runs as :attr:`runs` gives them, checked (``ValueError`` when
        they are not runs of a shoot)."""
        finished = cls()
        for run in runs:
            if (
                not isinstance(run, list)
                or len(run) != 3
                or any(type(value) is not int for value in run)
                or run[0] < 0
                or run[1] < 1
                or run[2] < 1
            ):
                raise ValueError(f"not a run of finished pictures: {run!r}")
            first, frame, count = run
            if not finished.can_add(first, frame):
                raise ValueError(f"runs out of order at picture {first + 1}")
            finished.runs.append([first, frame, count])
            finished.count += count
        return finished

    def __len__(self) -> int:
        return self.count

    def can_add(self, picture: int, frame: int) -> bool:
        """Whether ``picture`` on ``frame`` comes after every finished one."""
        if not self.runs:
            return True
        first, start, count = self.runs[-1]
        return picture >= first + count and frame >= start + count

    def add(self, picture: int, frame: int) -> None:
        if not self.can_add(picture, frame):
            raise ValueError(f"picture {picture + 1} on frame {frame} is not after the others")
        last = self.runs[-1] if self.runs else None
        if last is not None and picture == last[0] + last[2] and frame == last[1] + last[2]:
            last[2] += 1
        else:
            self.runs.append([picture, frame, 1])
        self.count += 1

    def _run_of(self, picture: int) -> list[int] | None:
        index = bisect.bisect_right(self.runs, picture, key=lambda run: run[0]) - 1
        if index < 0:
            return None
        run = self.runs[index]
        return run if picture < run[0] + run[2] else None

    def frame_of(self, picture: int) -> int | None:
        run = self._run_of(picture)
        return None if run is None else run[1] + picture - run[0]

    def __contains__(self, picture: int) -> bool:
        return self._run_of(picture) is not None

    def last_frame(self) -> int | None:
        if not self.runs:
            return None
        _, frame, count = self.runs[-1]
        return frame + count - 1

    def holds(self, frame: int) -> bool:
        """Whether a finished picture is on ``frame``."""
        index = bisect.bisect_right(self.runs, frame, key=lambda run: run[1]) - 1
        return index >= 0 and frame < self.runs[index][1] + self.runs[index][2]

    def remove_frame(self, frame: int) -> bool:
        """Forgets the picture on ``frame`` when it is the last finished
        (the frame in the gate, fogged before it left); whether it was."""
        if self.last_frame() != frame:
            return False
        self.runs[-1][2] -= 1
        if not self.runs[-1][2]:
            self.runs.pop()
        self.count -= 1
        return True

    def next_missing(self, start: int, pictures: int) -> int | None:
        """The first picture from ``start`` on, below ``pictures``, that is
        not finished."""
        picture = start
        while picture < pictures:
            run = self._run_of(picture)
            if run is None:
                return picture
            picture = run[0] + run[2]
        return None

    def items(self) -> Iterator[tuple[int, int]]:
        """Every finished picture and its frame, in order."""
        for first, frame, count in self.runs:
            for offset in range(count):
                yield first + offset, frame + offset
