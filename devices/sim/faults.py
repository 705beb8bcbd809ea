"""Fault injection for the simulators: each fault has a probability per
opportunity (per byte for line faults, per command for the others), drawn
from a seeded generator so that a failing case can be replayed."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field


@dataclass
class Faults:
    """Probabilities of each fault.

    Attributes
    ----------
    drop_byte, corrupt_byte
        Per byte received: the byte vanishes, or one bit of it flips.
    lose_reply
        Per command: the device executes it but its reply never comes.
    ignore_command
        Per command: the device never sees it (no execution, no reply).
    busy
        Per command: the device refuses it as busy (try again). The 8-bit
        frame buffer is then busy for ``busy_time`` seconds (at most 1, as
        its protocol promises), refusing all but IDENT and STATUS.
    disconnect
        Per command: the device goes away for ``outage`` seconds, dropping
        everything sent meanwhile, then comes back with its memory.
    power_cycle
        Per command: the device loses power: memory and tables are reset
        and the lost-memory flag is set; the command is lost.
    slip, double
        Per film advance of the Matrix 3000: the claw slips (the film
        stays where it was), or pulls the film on two frames (the one
        between is left blank); the film transport's faults, which an
        animation back's single-frame advance must catch.
    """

    drop_byte: float = 0.0
    corrupt_byte: float = 0.0
    lose_reply: float = 0.0
    ignore_command: float = 0.0
    busy: float = 0.0
    disconnect: float = 0.0
    power_cycle: float = 0.0
    slip: float = 0.0
    double: float = 0.0
    outage: float = 0.3
    busy_time: float = 0.05
    seed: int = 0
    random: random.Random = field(init=False, repr=False)
    injected: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        self.random = random.Random(self.seed)

    def happens(self, probability: float) -> bool:
        """Draws whether a fault of this probability happens now."""
        happened = probability > 0 and self.random.random() < probability
        self.injected += happened
        return happened

    def command_fault(self) -> str | None:
        """Which fault strikes a command arriving now: ``ignore_command``,
        ``power_cycle``, ``disconnect`` or ``busy`` (drawn in that order,
        the first that happens), or ``None``."""
        for kind in ("ignore_command", "power_cycle", "disconnect", "busy"):
            if self.happens(getattr(self, kind)):
                return kind
        return None

    def line(self, data: bytes) -> bytes:
        """What arrives of ``data`` after the line faults."""
        if not (self.drop_byte or self.corrupt_byte) or not data:
            return data
        import numpy as np

        generator = np.random.default_rng(self.random.getrandbits(64))
        values = np.frombuffer(data, dtype=np.uint8).copy()
        if self.corrupt_byte:
            hit = generator.random(len(values)) < self.corrupt_byte
            bits = generator.integers(0, 8, int(hit.sum()))
            values[hit] ^= (1 << bits).astype(np.uint8)
            self.injected += int(hit.sum())
        if self.drop_byte:
            kept = generator.random(len(values)) >= self.drop_byte
            self.injected += int((~kept).sum())
            values = values[kept]
        arrived: bytes = values.tobytes()
        return arrived

    @classmethod
    def parse(cls, text: str) -> Faults:
        """``"drop_byte=1e-4,busy=0.01,seed=3"`` (the ``--faults`` option)."""
        values: dict[str, float] = {}
        names = {name for name in cls.__dataclass_fields__ if name not in ("random", "injected")}
        for item in filter(None, (part.strip() for part in text.split(","))):
            name, _, value = item.partition("=")
            if name not in names:
                raise ValueError(
                    f"unknown fault {name!r}: expected one of {', '.join(sorted(names))}"
                )
            try:
                values[name] = float(value)
            except ValueError:
                raise ValueError(f"fault {name}: expected a number, not {value!r}") from None
        for name, number in values.items():
            _check_value(name, number)
        seed = int(values.pop("seed", 0))
        return cls(seed=seed, **values)


def _check_value(name: str, value: float) -> None:
    """Probabilities lie in 0..1, a busy spell lasts at most 1 s, an outage
    is a finite time; anything else would make the fault mean nothing."""
    if name in ("outage", "seed"):
        ok = math.isfinite(value) and value >= 0
        expected = "a number of 0 or more"
    else:
        ok = 0 <= value <= 1
        expected = "seconds from 0 to 1" if name == "busy_time" else "a probability from 0 to 1"
    if not ok:
        raise ValueError(f"fault {name}: expected {expected}, not {value:g}")
