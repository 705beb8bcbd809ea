"""A banded render renders the next band on a thread of its own while the
caller works on the one it has (issue 21, item 8: the writing overlaps
the tracing): the same bands, no band rendered beyond the next, a failure
raised at the band it belongs to, and a caller that stops early leaves no
render running."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from portray.compiler import compiled_scene
from portray.rendering import BandedRender, RenderSettings, render_compiled

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(scope="module")
def glass8() -> object:
    return compiled_scene(SCENES / "glass8.scn")


def _band_threads() -> list[threading.Thread]:
    return [thread for thread in threading.enumerate() if thread.name == "portray band"]


class _Boom(Exception):
    pass


def test_the_next_band_renders_while_the_caller_holds_this_one(glass8: object) -> None:
    settings = RenderSettings(width=40, height=30, tile_size=8)
    whole = render_compiled(glass8, settings)  # type: ignore[arg-type]
    reports: list[tuple[int, int]] = []
    stream = BandedRender(glass8, settings, lambda d, t: reports.append((d, t)), rows=8)  # type: ignore[arg-type]
    bands = iter(stream)
    first = next(bands)
    # The second band (5 tiles of 8 x 8 across) renders meanwhile: its end
    # is reported without another band being asked for, and no later one.
    deadline = time.monotonic() + 60
    while reports[-1] != (10, 20) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    assert reports[-1] == (10, 20)
    rest = list(bands)
    assert np.array_equal(np.concatenate([first, *rest]), whole.xyz)
    assert reports[-1] == (20, 20)
    assert stream.counters["refined_pixels"] == whole.counters["refined_pixels"]
    assert _band_threads() == []


def test_a_failing_band_raises_after_the_bands_before_it(glass8: object) -> None:
    settings = RenderSettings(width=24, height=24, tile_size=8)

    def progress(done: int, total: int) -> None:
        if done > 6:  # within the third band of 8 rows (3 tiles each)
            raise _Boom

    stream = BandedRender(glass8, settings, progress, rows=8)  # type: ignore[arg-type]
    taken = []
    with pytest.raises(_Boom):
        for band in stream:
            taken.append(band)
    assert len(taken) == 2
    assert _band_threads() == []


def test_a_caller_that_stops_early_leaves_no_render_running(glass8: object) -> None:
    settings = RenderSettings(width=64, height=64, tile_size=8)
    stream = BandedRender(glass8, settings, rows=8)  # type: ignore[arg-type]
    bands = iter(stream)
    first = next(bands)
    bands.close()  # what a failed write does to the generator
    assert _band_threads() == []
    # The counters hold the band taken, not the one stopped.
    alone = BandedRender(glass8, settings, rows=8)  # type: ignore[arg-type]
    alone.regions = alone.regions[:1]
    (only,) = list(alone)
    assert np.array_equal(only, first)
    for name in ("primary_rays", "refined_pixels"):
        assert stream.counters[name] == alone.counters[name]
