"""The shoot journal: one JSON object per line, appended and flushed to
disk before and after every step that touches film, so that a shoot cut
short (a fault, Ctrl-C, a crash) can be resumed without exposing anything
twice. The recorder's own status (frame counter, this frame's exposures)
is the other half of the truth; :mod:`recorder.exposure` reconciles both.

The journal checks itself (docs/shoot.md). Each line carries a digest of
the line before it and of its own content, so that a line changed,
removed, repeated or moved inside the journal breaks the chain; the lines
are replayed as a shoot, so that a journal which no shoot could have
written is refused; and at a resume the replayed state must be one the
recorder can be in (lines removed at the end keep the chain intact, but
the recorder's frame counter and exposures have moved on past them).
Only a last line without its newline, cut short by a crash, is dropped.

A shoot of thousands of frames writes a checkpoint every
:data:`CHECKPOINT_FRAMES` frames: the whole state (the frame in the gate,
the finished pictures as runs, the spoiled frames). Opening a journal
reads its first line and only its lines from the checkpoint before the
last one, so that a resume does the same work after ten frames or ten
thousand; the last checkpoint must be what the lines before it replay
to. A journal shorter than two checkpoints (every roll of slides) is read
and replayed whole.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from devices.matrix3000.protocol import CHANNEL_LETTERS, Flags, Status
from portray.errors import PortrayError
from recorder.films import FILMS
from recorder.finished import Finished

NAME = "journal.jsonl"
FORMAT = 2
# The digest chain starts from this, so a journal of another format (or
# another program) never verifies by accident.
CHAIN_START = "portray shoot journal 2"
# A roll of 99 frames writes well under a megabyte: a journal read whole is
# never larger, and one read from its checkpoints never reads more from its end.
LARGEST = 16 * 1024 * 1024
# Frames (advances and loads) between checkpoints.
CHECKPOINT_FRAMES = 64
CHECKPOINT_MARK = b'\n{"event": "checkpoint"'
TAIL_BLOCK = 256 * 1024
UNSAFE = "the roll cannot be resumed safely: start the shoot again in a new roll folder"


class JournalError(PortrayError):
    """A journal that cannot be trusted to resume from."""


class Inconsistent(ValueError):
    """An entry that no shoot could have written after the ones before."""


def canonical(entry: dict[str, Any]) -> str:
    return json.dumps(entry, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def chained(previous: str, entry: dict[str, Any]) -> str:
    """The digest of a line: the previous line's digest and this content."""
    return hashlib.sha256(f"{previous}\n{canonical(entry)}".encode()).hexdigest()


@dataclass
class Replay:
    """What the journal says has happened, entry by entry: the frame in
    the gate (``position``, 0 when there is no film), what is on it and
    which picture was begun on it (``owner``), and every picture's frame.
    ``restoring``: the next checkpoint is where the reading begins, and is
    taken as the state rather than checked against it."""

    header: dict[str, Any] | None = None
    position: int = 0
    film_end: int | None = None
    exposed: str = ""
    in_flight: str | None = None
    doomed: bool = False
    advance_pending: bool = False
    done: Finished = field(default_factory=Finished)
    spoiled: set[int] = field(default_factory=set)
    owner: int | None = None
    advances: int = 0  # advances and loads since the last checkpoint
    lines: int = 0  # entries applied so far
    restoring: bool = False

    def apply(self, entry: dict[str, Any]) -> None:
        event = entry.get("event")
        step = self._steps().get(event) if isinstance(event, str) else None
        if step is None:
            raise Inconsistent(f"an unknown entry {event!r}")
        if self.header is None and event != "shoot":
            raise Inconsistent("the journal does not begin with the shoot's description")
        step(entry)
        self.lines += 1

    def _steps(self) -> dict[str, Callable[[dict[str, Any]], None]]:
        return {
            "shoot": self._shoot,
            "loaded": self._loaded,
            "begin": self._begin,
            "exposing": self._exposing,
            "exposed": self._exposed,
            "interrupted": self._interrupted,
            "spoiled": self._spoiled,
            "done": self._done,
            "advanced": self._advanced,
            "checkpoint": self._checkpoint,
        }

    # The entries.

    def _shoot(self, entry: dict[str, Any]) -> None:
        if self.header is not None:
            raise Inconsistent("a second shoot description")
        _number(entry, "pictures", 1)
        frame = _number(entry, "frame", 0)
        if entry.get("film") not in FILMS or not isinstance(entry.get("exposures"), str):
            raise Inconsistent("a shoot description without its film or first frame")
        self.header = entry
        # ``left`` is null when the recorder had no film (it is loaded next).
        if entry.get("left") is not None:
            self.position = frame
            self.film_end = frame + _number(entry, "left", 0)
            self.exposed = entry["exposures"]

    def _loaded(self, entry: dict[str, Any]) -> None:
        self.film_end = _number(entry, "frames", 1)
        self.position, self.exposed, self.doomed = 1, "", False
        self.in_flight, self.advance_pending, self.owner = None, False, None
        self.advances += 1

    def _begin(self, entry: dict[str, Any]) -> None:
        picture, frame = self._picture(entry), self._here(entry)
        if picture in self.done or frame in self.spoiled or self.advance_pending:
            raise Inconsistent(f"picture {picture + 1} begun where it cannot be")
        self.owner = picture

    def _exposing(self, entry: dict[str, Any]) -> None:
        letter = self._owned_channel(entry)
        # Announced again after a resume found that it did not happen.
        again = self.in_flight == letter
        if letter in self.exposed or (self.in_flight is not None and not again):
            raise Inconsistent(f"a second exposure of channel {letter} on one frame")
        self.in_flight = letter

    def _exposed(self, entry: dict[str, Any]) -> None:
        if self._owned_channel(entry) != self.in_flight:
            raise Inconsistent("an exposure finished that was not begun")
        self.exposed += self.in_flight
        self.in_flight = None

    def _interrupted(self, entry: dict[str, Any]) -> None:
        if self._owned_channel(entry) != self.in_flight:
            raise Inconsistent("an exposure interrupted that was not begun")
        self.in_flight, self.doomed = None, True

    def _spoiled(self, entry: dict[str, Any]) -> None:
        frame = self._here(entry)
        # A frame holding a finished picture may be fogged before it
        # leaves the gate: the picture is shot again.
        self.done.remove_frame(frame)
        self.spoiled.add(frame)
        self.in_flight, self.doomed, self.advance_pending = None, True, True

    def _done(self, entry: dict[str, Any]) -> None:
        picture, frame = self._picture(entry), self._here(entry)
        if self.owner != picture or picture in self.done:
            raise Inconsistent(f"picture {picture + 1} finished on frame {frame}, not its own")
        if sorted(self.exposed) != ["B", "G", "R"] or self.doomed or self.in_flight:
            raise Inconsistent(f"frame {frame} finished without its three exposures")
        if self.done.holds(frame):
            raise Inconsistent(f"a second picture on frame {frame}")
        if not self.done.can_add(picture, frame):
            raise Inconsistent(f"picture {picture + 1} finished out of order")
        self.done.add(picture, frame)
        self.advance_pending = True

    def _advanced(self, entry: dict[str, Any]) -> None:
        frame = _number(entry, "frame", 1)
        if not self.advance_pending or frame <= self.position:
            raise Inconsistent(f"an advance to frame {frame} from frame {self.position}")
        self.position, self.exposed, self.doomed = frame, "", False
        self.in_flight, self.advance_pending, self.owner = None, False, None
        self.advances += 1

    def _checkpoint(self, entry: dict[str, Any]) -> None:
        """The state between two frames, written down: where a reading
        begins (``restoring``), or else what the lines before replay to."""
        if not self.restoring and not self._between_frames():
            raise Inconsistent("a checkpoint in the middle of a frame")
        if _number(entry, "line", 2) != self.lines + 1:
            raise Inconsistent(f"a checkpoint that says it is line {entry.get('line')!r}")
        try:
            done = Finished.from_runs(entry.get("done"))  # type: ignore[arg-type]
        except (ValueError, TypeError) as error:
            raise Inconsistent(f"a checkpoint's finished pictures: {error}") from None
        spoiled = entry.get("spoiled")
        if not isinstance(spoiled, list) or any(type(f) is not int or f < 1 for f in spoiled):
            raise Inconsistent("a checkpoint's spoiled frames")
        position = _number(entry, "position", 0)
        film_end = entry.get("film_end")
        if film_end is not None:
            film_end = _number(entry, "film_end", position)
        if self.restoring:
            self.position, self.film_end, self.done = position, film_end, done
            self.spoiled, self.owner, self.restoring = set(spoiled), None, False
            self.exposed, self.in_flight, self.doomed, self.advance_pending = "", None, False, False
        elif self.checkpoint() != {**entry, "event": "checkpoint"}:
            raise Inconsistent("a checkpoint that is not what the lines before it say")
        self.advances = 0

    def checkpoint(self) -> dict[str, Any]:
        """The checkpoint entry of this state (between two frames)."""
        return {
            "event": "checkpoint",
            "line": self.lines + 1,
            "position": self.position,
            "film_end": self.film_end,
            "done": [list(run) for run in self.done.runs],
            "spoiled": sorted(self.spoiled),
        }

    def checkpoint_due(self) -> bool:
        return self._between_frames() and self.advances >= CHECKPOINT_FRAMES

    def _between_frames(self) -> bool:
        return not (
            self.exposed
            or self.in_flight
            or self.doomed
            or self.advance_pending
            or self.owner is not None
        )

    # Checks shared by the entries.

    def _picture(self, entry: dict[str, Any]) -> int:
        assert self.header is not None
        picture = _number(entry, "picture", 0)
        if picture >= self.header["pictures"]:
            raise Inconsistent(f"picture {picture + 1} of a shoot of {self.header['pictures']}")
        return picture

    def _here(self, entry: dict[str, Any]) -> int:
        frame = _number(entry, "frame", 1)
        if frame != self.position:
            raise Inconsistent(f"frame {frame}, while frame {self.position} is in the gate")
        return frame

    def _owned_channel(self, entry: dict[str, Any]) -> str:
        picture, frame = self._picture(entry), self._here(entry)
        if self.owner != picture or self.doomed or self.advance_pending:
            raise Inconsistent(f"an exposure of picture {picture + 1} on frame {frame}")
        channel = entry.get("channel")
        if channel not in ("red", "green", "blue"):
            raise Inconsistent(f"an exposure of channel {channel!r}")
        return CHANNEL_LETTERS[channel]

    # What the recorder may show after this journal.

    def disagreement(self, status: Status) -> str | None:
        """Why the recorder cannot be where this journal left it, or None.
        A crash leaves at most the step after the last entry undone in the
        journal: an exposure it announced, or the advance after a finished
        or spoiled frame."""
        if self.position == 0:
            if status.flags & Flags.NO_FILM or (status.frame == 1 and not status.exposures):
                return None
            return f"the journal began without film, but the recorder is at frame {status.frame}"
        if status.flags & Flags.NO_FILM:
            return f"the recorder has no film, but the journal frame {self.position} in the gate"
        if status.frame == self.position + 1 and self.advance_pending and not status.exposures:
            return None
        if status.frame != self.position:
            return f"the journal has frame {self.position} in the gate, the recorder {status.frame}"
        if self.doomed or self.exposed == status.exposures:
            return None
        # The exposure in flight was made, or cut short, or went wrong in a
        # way that spoils the frame; it did not undo what was on it before.
        new = status.exposures[len(self.exposed) :]
        if (
            self.in_flight is not None
            and status.exposures.startswith(self.exposed)
            and (new in (self.in_flight, self.in_flight.lower()) or spoils(status.exposures))
        ):
            return None
        return (
            f"frame {status.frame} holds exposures {status.exposures or 'none'}, the journal "
            f"{self.exposed or 'none'}"
        )

    def frames_left(self) -> int | None:
        """Frames still usable on the roll, when the journal knows its length."""
        if self.film_end is None:
            return None
        usable = not (self.advance_pending or self.doomed) and (
            not self.exposed or self.owner is not None
        )
        return self.film_end - self.position + int(usable)


def _checkpointed_tail(file: IO[bytes], size: int) -> tuple[bytes, bytes] | None:
    """The line before the journal's second-last checkpoint and everything
    from that checkpoint to the end, read backwards from the end; ``None``
    when there are not two checkpoints within :data:`LARGEST` bytes of it."""
    data = b""
    position = size
    while position > 0 and size - position < LARGEST:
        step = min(TAIL_BLOCK, position)
        position -= step
        file.seek(position)
        data = file.read(step) + data
        last = data.rfind(CHECKPOINT_MARK)
        mark = data.rfind(CHECKPOINT_MARK, 0, last) if last > 0 else -1
        if mark < 0:
            continue
        before = data.rfind(b"\n", 0, mark)
        if before >= 0 or position == 0:
            return data[before + 1 : mark], data[mark + 1 :]
    return None


def spoils(exposures: str) -> bool:
    """Whether a frame's exposures spoil it: one cut short (lower case), one
    that is not a colour channel's, or a channel exposed twice."""
    return any(letter not in "RGB" for letter in exposures) or len(set(exposures)) != len(exposures)


def _number(entry: dict[str, Any], key: str, least: int) -> int:
    value = entry.get(key)
    if type(value) is not int or value < least:
        raise Inconsistent(f"{key} {value!r} in a {entry.get('event')!r} entry")
    return value


@dataclass
class Journal:
    path: Path
    replay: Replay = field(default_factory=Replay)
    digest: str = CHAIN_START
    lines: int = 0
    # Bytes of a last line cut short by a crash, removed before the next entry.
    torn_tail: int = 0
    # Lines read and checked when the journal was opened: the work of a
    # resume, the same however long the shoot before it.
    read: int = 0

    @classmethod
    def open(cls, folder: Path) -> Journal:
        """Reads and checks the journal in ``folder`` (none yet: an empty
        one); refuses one that is damaged or was changed. A journal with
        checkpoints is read from the one before the last."""
        if folder.exists() and not folder.is_dir():
            raise JournalError(
                f"{folder}: not a folder: give a roll folder, new or holding a shoot"
            )
        journal = cls(folder / NAME)
        journal._read()
        return journal

    def _read(self) -> None:
        path = self.path
        try:
            if not path.exists() and not path.is_symlink():
                return
            if not path.is_file():
                raise JournalError(f"{path}: not a regular file; {UNSAFE}")
            with path.open("rb") as file:
                size = os.fstat(file.fileno()).st_size
                tail = _checkpointed_tail(file, size)
                if tail is None and size > LARGEST:
                    raise JournalError(f"{path}: too large to be a shoot's journal; {UNSAFE}")
                file.seek(0)
                if tail is None:
                    self._check_lines(1, file.read().decode("utf-8"))
                    return
                header = file.readline(LARGEST).decode("utf-8")
            previous, rest = tail
            self._check_lines(1, header)
            self._check_from_checkpoint(previous.decode("utf-8"), rest.decode("utf-8"))
        except UnicodeDecodeError:
            raise JournalError(f"{path}: not a journal (not UTF-8 text); {UNSAFE}") from None
        except OSError as error:
            raise JournalError(f"{path}: cannot read the journal: {error.strerror}") from None

    def _check_lines(self, first: int, text: str) -> None:
        """Checks the lines of ``text``, numbered from ``first``; a last one
        without its newline is the crash's (dropped before the next entry)."""
        lines = text.split("\n")
        # No newline after the last line: the crash came while it was written.
        self.torn_tail = len(lines[-1].encode("utf-8"))
        for number, line in enumerate(lines[:-1], first):
            self._check_line(number, line)

    def _check_from_checkpoint(self, previous: str, text: str) -> None:
        """The lines from a checkpoint on: the chain continues from the
        digest of the line before it, and the checkpoint is the state."""
        first = text.split("\n", 1)[0]
        try:
            number = json.loads(first)["line"]
            digest = json.loads(previous)["digest"]
        except (json.JSONDecodeError, KeyError, TypeError):
            number, digest = None, None
        if type(number) is not int or number < 2 or not isinstance(digest, str):
            raise JournalError(f"{self.path}: a damaged checkpoint; {UNSAFE}")
        self.read += 1
        self.digest, self.lines = digest, number - 1
        self.replay.lines, self.replay.restoring = number - 1, True
        self._check_lines(number, text)

    def _check_line(self, number: int, line: str) -> None:
        where = f"{self.path}:{number}"
        self.read += 1
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            raise JournalError(f"{where}: a damaged journal line; {UNSAFE}") from None
        if not isinstance(entry, dict) or not isinstance(entry.get("digest"), str):
            if number == 1 and isinstance(entry, dict) and entry.get("event") == "shoot":
                raise JournalError(
                    f"{where}: a journal from an older portray, without digests; {UNSAFE}"
                )
            raise JournalError(f"{where}: a journal line without its digest; {UNSAFE}")
        digest = entry.pop("digest")
        if digest != chained(self.digest, entry):
            raise JournalError(
                f"{where}: the journal was changed after it was written (this line does not "
                f"follow from the lines before it); {UNSAFE}"
            )
        try:
            self.replay.apply(entry)
        except Inconsistent as error:
            raise JournalError(
                f"{where}: no shoot writes this journal ({error}); {UNSAFE}"
            ) from None
        self.digest, self.lines = digest, number

    def add(self, **entry: Any) -> None:
        """Appends an entry and waits until it is on disk. An entry that does
        not follow from the journal is a bug in the shoot, not the user's."""
        self.replay.apply(entry)
        digest = chained(self.digest, entry)
        line = json.dumps({**entry, "digest": digest}) + "\n"
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._cut_torn_tail()
            with self.path.open("a", encoding="utf-8") as file:
                file.write(line)
                file.flush()
                os.fsync(file.fileno())
        except OSError as error:
            then = "run again with --resume" if self.lines else "run it again"
            raise JournalError(
                f"{self.path}: cannot write the journal: {error.strerror}: make room on that "
                f"disk (or make the folder writable), then {then}"
            ) from None
        self.digest = digest
        self.lines += 1
        if self.replay.checkpoint_due():
            self.add(**self.replay.checkpoint())

    def _cut_torn_tail(self) -> None:
        if self.torn_tail:
            with self.path.open("r+b") as file:
                file.truncate(file.seek(0, os.SEEK_END) - self.torn_tail)
            self.torn_tail = 0

    def check_recorder(self, status: Status) -> None:
        """Refuses to resume when the recorder cannot be where the journal
        left it, before anything is exposed."""
        problem = self.replay.disagreement(status)
        if problem is not None:
            raise JournalError(
                f"{self.path}: the journal disagrees with the recorder: {problem} (lines were "
                f"removed from the journal's end, or the film was moved); {UNSAFE}"
            )

    # What the journal says.

    def header(self) -> dict[str, Any] | None:
        return self.replay.header

    def done_pictures(self) -> dict[int, int]:
        """Picture number to the frame that holds it, for finished pictures
        whose frame has not been found spoiled since (fogged by an opened
        door before it left the gate). Lists them all: :meth:`done_count`,
        :meth:`is_done`, :meth:`holds_picture` and :meth:`next_missing`
        answer without."""
        return dict(self.replay.done.items())

    def done_count(self) -> int:
        return len(self.replay.done)

    def is_done(self, picture: int) -> bool:
        return picture in self.replay.done

    def holds_picture(self, frame: int) -> bool:
        """Whether a finished picture is on ``frame``."""
        return self.replay.done.holds(frame)

    def next_missing(self, start: int) -> int | None:
        """The first picture of the shoot from ``start`` on not finished."""
        assert self.replay.header is not None
        return self.replay.done.next_missing(start, self.replay.header["pictures"])

    def spoiled_frames(self) -> set[int]:
        return set(self.replay.spoiled)

    def is_spoiled(self, frame: int) -> bool:
        return frame in self.replay.spoiled

    def doomed(self, frame: int) -> bool:
        """Whether ``frame`` is in the gate with an exposure that went wrong
        on it, not yet marked spoiled (the shoot stopped in between)."""
        return self.replay.doomed and frame == self.replay.position

    def frame_owner(self, frame: int) -> int | None:
        """The picture begun on ``frame``, if any (only the frame in the
        gate can hold a picture begun and not finished)."""
        return self.replay.owner if frame == self.replay.position else None

    def frames_left(self) -> int | None:
        return self.replay.frames_left()

    def summary(self) -> dict[str, Any]:
        """The roll as the journal has it, what ``roll.json`` holds: which
        frame each finished picture is on (picture numbers from 0, as
        strings) and the spoiled frames.

        Examples
        --------
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     journal = Journal.open(Path(folder))
        ...     journal.add(event="shoot", pictures=1, film="K25", frame=0, exposures="", left=None)
        ...     journal.summary()
        {'pictures': {}, 'spoiled': []}
        """
        return {
            "pictures": {str(p): f for p, f in sorted(self.done_pictures().items())},
            "spoiled": sorted(self.spoiled_frames()),
        }
