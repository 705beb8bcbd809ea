"""The import graph of the tree: which file uses which, the circles in it,
and the imports that run up the package order.

The packages stand in one order, each using only those before it:
devices → portray → recorder → calibration. The command line sits above
them all; its subcommands are wired by entry points in pyproject.toml, so no
file of a lower package names a higher one. Every import counts, wherever it
is written (module top, inside a function, under ``TYPE_CHECKING``), and so
does a string naming a higher package's module, the way an
``importlib.import_module`` call would be handed one.

Rust files count too: ``use crate::…``, ``crate::…`` paths and ``super::``
paths are edges between the files of a crate. A parent module's ``mod``
and ``pub use`` lines only gather and re-export its children, so they are
not edges; a file that re-exports a sibling's item is one.

Run ``python tools/import_graph.py`` for a report (exit 1 when a circle or an
upward import is found); ``tests/test_architecture.py`` asserts the same.
"""

from __future__ import annotations

import ast
import re
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("devices", "portray", "recorder", "calibration")
"""The Python packages, lowest first: each may use only those before it."""


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    where: str


def python_modules(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the packages by dotted name (a package by its own name)."""
    modules: dict[str, Path] = {}
    for package in PACKAGES:
        # A compiled extension is known by its stub.
        paths = [*(root / package).rglob("*.py"), *(root / package).rglob("*.pyi")]
        for path in sorted(paths):
            if path.suffix == ".pyi" and path.with_suffix(".py").exists():
                continue
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def python_edges(root: Path = ROOT) -> list[Edge]:
    """One edge for each import (and module-naming string) in the packages."""
    modules = python_modules(root)
    edges = []
    for name, path in modules.items():
        if path.suffix == ".pyi":
            # A stub names types for the checker; the compiled module it
            # describes runs no Python import.
            continue
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text, str(path))
        is_package = path.name == "__init__.py"
        # Strings count only where a module could be imported by name.
        dynamic = "import_module" in text or "__import__" in text
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and not dynamic:
                continue
            for target in _imported(node, name, is_package, modules):
                if target != name:
                    where = f"{path.relative_to(root)}:{getattr(node, 'lineno', 0)}"
                    edges.append(Edge(name, target, where))
    return edges


def _imported(
    node: ast.AST, module: str, is_package: bool, modules: dict[str, Path]
) -> Iterator[str]:
    # Each name is resolved to the deepest module of the tree it names.
    if isinstance(node, ast.Import):
        for alias in node.names:
            yield from _known(alias.name, modules)
    elif isinstance(node, ast.ImportFrom):
        base = node.module or ""
        if node.level:
            parts = module.split(".")
            keep = len(parts) - node.level + (1 if is_package else 0)
            base = ".".join(parts[:keep] + ([base] if base else []))
        for alias in node.names:
            full = f"{base}.{alias.name}"
            yield from _known(full if full in modules else base, modules)
    elif isinstance(node, ast.Constant) and isinstance(node.value, str):
        text = node.value.split(":")[0]
        if re.fullmatch(r"[a-z_]+(\.[a-z_0-9]+)+", text) and text.split(".")[0] in PACKAGES:
            yield from _known(text, modules)


def _known(name: str, modules: dict[str, Path]) -> Iterator[str]:
    while name:
        if name in modules:
            yield name
            return
        name = name.rpartition(".")[0]


def rust_edges(root: Path = ROOT) -> list[Edge]:
    """Edges between the files of each crate under crates/."""
    edges = []
    for crate in sorted((root / "crates").glob("*/src")):
        files = {_rust_module(path, crate): path for path in sorted(crate.rglob("*.rs"))}
        for module, path in files.items():
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                code = line.split("//")[0]
                if re.match(r"\s*(pub(\(\w+\))?\s+)?mod\s", code):
                    continue
                for target in _rust_targets(code, module, files):
                    if target != module and not _gathers(module, target, code):
                        where = f"{path.relative_to(root)}:{number}"
                        edges.append(
                            Edge(
                                f"{crate.parent.name}::{module}",
                                f"{crate.parent.name}::{target}",
                                where,
                            )
                        )
    return edges


def _rust_module(path: Path, crate: Path) -> str:
    parts = list(path.relative_to(crate).with_suffix("").parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts.pop()
    return "::".join(["crate", *parts])


def _rust_targets(code: str, module: str, files: dict[str, Path]) -> Iterator[str]:
    for match in re.finditer(r"\b((?:crate|super|self)(?:::\w+)+)", code):
        path = match.group(1).split("::")
        # super / self are relative to the file's own module.
        here = module.split("::")
        while path and path[0] in ("super", "self"):
            if path.pop(0) == "super":
                here = here[:-1]
        if path and path[0] == "crate":
            here, path = ["crate"], path[1:]
        name = "::".join(here + path)
        yield from _known_rust(name, files)
    for match in re.finditer(r"\buse\s+crate::\{([^}]*)\}", code):
        for item in match.group(1).split(","):
            item = item.strip().split("::")[0]
            if item:
                yield from _known_rust(f"crate::{item}", files)


def _known_rust(name: str, files: dict[str, Path]) -> Iterator[str]:
    while "::" in name:
        if name in files:
            yield name
            return
        name = name.rpartition("::")[0]


def _gathers(module: str, target: str, code: str) -> bool:
    """A parent re-exporting its own child's items (``pub use child::X``)."""
    return (
        target.startswith(module + "::") and re.match(r"\s*pub(\(\w+\))?\s+use\s", code) is not None
    )


def circles(edges: Iterable[Edge]) -> list[list[str]]:
    """The strongly connected groups of two or more files (Tarjan)."""
    graph: dict[str, set[str]] = {}
    for edge in edges:
        graph.setdefault(edge.source, set()).add(edge.target)
        graph.setdefault(edge.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for following in sorted(graph[node]):
            if following not in index:
                visit(following)
                low[node] = min(low[node], low[following])
            elif following in on_stack:
                low[node] = min(low[node], index[following])
        if low[node] == index[node]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == node:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def upward(edges: Iterable[Edge]) -> list[Edge]:
    """Imports from a package to one after it in :data:`PACKAGES`."""
    rank = {package: number for number, package in enumerate(PACKAGES)}
    return [
        edge
        for edge in edges
        if edge.source.split(".")[0] in rank
        and rank[edge.target.split(".")[0]] > rank[edge.source.split(".")[0]]
    ]


def main() -> int:
    edges = python_edges() + rust_edges()
    found = circles(edges)
    up = upward(edges)
    for group in found:
        print("circle: " + " <-> ".join(group))
        members = set(group)
        for edge in edges:
            if edge.source in members and edge.target in members:
                print(f"  {edge.source} -> {edge.target} ({edge.where})")
    for edge in up:
        print(f"upward: {edge.source} -> {edge.target} ({edge.where})")
    print(f"{len(edges)} imports, {len(found)} circles, {len(up)} upward imports")
    return 1 if found or up else 0


if __name__ == "__main__":
    sys.exit(main())
