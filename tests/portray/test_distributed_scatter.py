"""A worker lost just before a render: sending the scene to every worker
fails for a moment (Dask's KeyError while the lost worker is still on the
scheduler's list); the render tries again, and when it cannot, stops with
the cluster's own clear error."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from portray import distributed
from portray.compiler import compiled_scene
from portray.distributed import Cluster, ClusterError
from portray.rendering import render_compiled
from portray.settings import RenderSettings

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SETTINGS = RenderSettings(width=32, height=24)


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    with Cluster("local:2") as started:
        yield started


def _failing_scatter(cluster: Cluster, failures: int, monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The cluster's scatter raising KeyError ``failures`` times, then
    sending; the calls counted."""
    calls = [0]
    scatter = cluster.client.scatter

    def flaky(*args: Any, **kwargs: Any) -> Any:
        calls[0] += 1
        if calls[0] <= failures:
            raise KeyError("tcp://127.0.0.1:1")
        return scatter(*args, **kwargs)

    monkeypatch.setattr(cluster.client, "scatter", flaky)
    monkeypatch.setattr(distributed, "SCATTER_PAUSE", 0.01)
    return calls


def test_a_scatter_that_fails_for_a_moment_is_tried_again(
    cluster: Cluster, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiled, settings = compiled_scene(SCENES / "glass8.scn"), SETTINGS
    calls = _failing_scatter(cluster, 2, monkeypatch)
    [result] = cluster.render([(compiled, settings)])
    assert calls[0] == 3
    assert np.array_equal(result.xyz, render_compiled(compiled, settings).xyz)
    calls[0] = 0
    bands = list(cluster.render_bands(compiled, settings))
    assert calls[0] == 3
    assert np.array_equal(np.concatenate(bands), result.xyz)


def test_a_scatter_that_keeps_failing_is_the_clusters_clear_error(
    cluster: Cluster, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiled, settings = compiled_scene(SCENES / "glass8.scn"), SETTINGS
    _failing_scatter(cluster, distributed.SCATTER_TRIES, monkeypatch)
    message = (
        rf"the render on {re.escape(cluster.scheduler)} stopped after 0 of \d+ units: KeyError: "
    )
    with pytest.raises(ClusterError, match=message):
        cluster.render([(compiled, settings)])
    _failing_scatter(cluster, distributed.SCATTER_TRIES, monkeypatch)
    with pytest.raises(ClusterError, match=message):
        list(cluster.render_bands(compiled, settings))
