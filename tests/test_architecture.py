"""The package order holds: no circles of files that import each other, and
no import from a package to one above it (devices → portray → recorder →
calibration → the command line). ``tools/import_graph.py`` draws the graph;
``docs/architecture.md`` explains the order."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent


def _graph() -> ModuleType:
    spec = importlib.util.spec_from_file_location("import_graph", ROOT / "tools/import_graph.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["import_graph"] = module
    spec.loader.exec_module(module)
    return module


def test_the_graph_sees_the_imports_it_judges() -> None:
    graph = _graph()
    edges = graph.python_edges()
    # A function-level import, a TYPE_CHECKING import and the extension by its stub.
    assert any(e.source == "portray.cli" and e.target == "portray.rendering" for e in edges)
    assert any(e.target == "portray._core" for e in edges)
    assert graph.rust_edges()


def test_no_circles() -> None:
    graph = _graph()
    assert graph.circles(graph.python_edges() + graph.rust_edges()) == []


def test_no_import_runs_up_the_package_order() -> None:
    graph = _graph()
    assert [
        f"{e.source} -> {e.target} ({e.where})" for e in graph.upward(graph.python_edges())
    ] == []


def test_a_circle_and_an_upward_import_are_found() -> None:
    graph = _graph()
    edges = [
        graph.Edge("portray.a", "portray.b", "a.py:1"),
        graph.Edge("portray.b", "portray.a", "b.py:1"),
        graph.Edge("portray.b", "recorder.c", "b.py:2"),
    ]
    assert graph.circles(edges) == [["portray.a", "portray.b"]]
    assert [e.where for e in graph.upward(edges)] == ["b.py:2"]
