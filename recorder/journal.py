"""The shoot journal: one JSON object per line, appended and flushed to
disk before and after every step that touches film, so that a shoot cut
short (a fault, Ctrl-C, a crash) can be resumed without exposing anything
twice. The recorder's own status (frame counter, this frame's exposures)
is the other half of the truth; :mod:`recorder.shoot` reconciles both."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from portray.errors import PortrayError

NAME = "journal.jsonl"


class JournalError(PortrayError):
    """A journal that cannot be trusted to resume from."""


@dataclass
class Journal:
    path: Path
    entries: list[dict[str, Any]] = field(default_factory=list)

    @classmethod
    def open(cls, folder: Path) -> Journal:
        """Reads the journal; a last line cut short by a crash is dropped
        from the file, so that the next entry starts on a line of its own."""
        path = folder / NAME
        entries = []
        if path.exists():
            try:
                text = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as error:
                raise JournalError(f"{path}: cannot read the journal: {error}") from None
            lines = text.split("\n")
            complete, last = lines[:-1], lines[-1]
            for number, line in enumerate(complete, 1):
                if not line.strip():
                    continue
                try:
                    entries.append(json.loads(line))
                except json.JSONDecodeError:
                    raise JournalError(
                        f"{path}:{number}: a damaged journal line; the roll cannot be resumed "
                        "safely from it"
                    ) from None
            if last:
                # No newline after it: the crash came while it was written.
                with path.open("r+", encoding="utf-8") as file:
                    file.truncate(len(text.encode("utf-8")) - len(last.encode("utf-8")))
        return cls(path, entries)

    def add(self, **entry: Any) -> None:
        self.entries.append(entry)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", encoding="utf-8") as file:
            file.write(json.dumps(entry) + "\n")
            file.flush()
            os.fsync(file.fileno())

    # What the journal says.

    def header(self) -> dict[str, Any] | None:
        return next((e for e in self.entries if e.get("event") == "shoot"), None)

    def done_pictures(self) -> dict[int, int]:
        """Picture number to the frame that holds it, for finished pictures
        whose frame has not been found spoiled since (fogged by an opened
        door before it left the gate)."""
        spoiled = self.spoiled_frames()
        return {
            e["picture"]: e["frame"]
            for e in self.entries
            if e.get("event") == "done" and e["frame"] not in spoiled
        }

    def spoiled_frames(self) -> set[int]:
        return {e["frame"] for e in self.entries if e.get("event") == "spoiled"}

    def frame_owner(self, frame: int) -> int | None:
        """The picture begun on ``frame``, if any."""
        owner = None
        for entry in self.entries:
            if entry.get("event") == "begin" and entry["frame"] == frame:
                owner = entry["picture"]
        return owner
