"""The package's shape: no import cycle, plugins on public interfaces only, no giant units.

Read from the source with `ast`, so nothing is imported: every import of a `tracking_zoo` module by a
`tracking_zoo` module counts, at module level or inside a function (a local import that exists only
to break a cycle is still a cycle).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "tracking_zoo"
PLUGINS = ROOT / "plugins"
MAX_CLASS_LINES = 300
MAX_FUNCTION_LINES = 80


def _module_name(path: Path, base: Path) -> str:
    parts = list(path.relative_to(base).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _python_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


def _plugin_dirs() -> list[Path]:
    return sorted(p for p in PLUGINS.glob("tz_*") if p.is_dir())


def _imported_modules(path: Path, module: str) -> set[str]:
    """Every module an import statement in `path` names (relative imports resolved).

    `from a.b import c` names `a.b.c` where that is a module and `a.b` otherwise; names that are no
    module of the tree at hand are left for the caller to drop.
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = module.split(".")
                drop = node.level - 1 if is_package else node.level
                anchor = anchor[: len(anchor) - drop] if drop else anchor
                base = ".".join(anchor + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                child = f"{base}.{alias.name}"
                names.add(child if _is_module(child) else base)
    return names


def _is_module(name: str) -> bool:
    for base in (ROOT, PLUGINS):
        stem = base.joinpath(*name.split("."))
        if stem.with_suffix(".py").is_file() or (stem / "__init__.py").is_file():
            return True
    return False


def _package_graph() -> dict[str, set[str]]:
    modules = {_module_name(p, ROOT): p for p in _python_files(PACKAGE)}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        graph[name] = {m for m in _imported_modules(path, name) if m in modules and m != name}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                item = stack.pop()
                on_stack.discard(item)
                component.append(item)
                if item == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_cycle_finder_sees_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_import_reader_sees_every_import(tmp_path: Path) -> None:
    source = tmp_path / "mod.py"
    source.write_text("import tz_a.b\nfrom .. import geometry\nfrom ..eval import metrics, nothing_here\n"
                      "def f():\n    from tz_c import thing\n")
    found = _imported_modules(source, "tracking_zoo.eval.mod")
    assert {"tz_a.b", "tracking_zoo.geometry", "tracking_zoo.eval.metrics", "tracking_zoo.eval", "tz_c"} == found


def test_no_import_cycle_in_the_package() -> None:
    cycles = _cycles(_package_graph())
    assert not cycles, "import cycles in tracking_zoo: " + "; ".join(" <-> ".join(c) for c in cycles)


@pytest.mark.parametrize("plugin", _plugin_dirs(), ids=lambda p: p.name)
def test_plugin_imports_no_other_plugin(plugin: Path) -> None:
    others = {p.name for p in _plugin_dirs()} - {plugin.name}
    offending = []
    for path in _python_files(plugin):
        module = _module_name(path, PLUGINS)
        for name in sorted(_imported_modules(path, module)):
            if name.split(".")[0] in others:
                offending.append(f"{path.relative_to(ROOT)}: {name}")
    assert not offending, f"{plugin.name} imports another plugin's modules:\n" + "\n".join(offending)


def _oversized(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            limit = MAX_CLASS_LINES
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            limit = MAX_FUNCTION_LINES
        else:
            continue
        length = node.end_lineno - node.lineno + 1
        if length > limit:
            found.append(f"{path.relative_to(ROOT)}:{node.name}:{length} lines (limit {limit})")
    return found


def _sized_files() -> list[Path]:
    files = _python_files(PACKAGE)
    for plugin in _plugin_dirs():
        files += _python_files(plugin)
    return files


@pytest.mark.parametrize("path", _sized_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_giant_class_or_function(path: Path) -> None:
    oversized = _oversized(path)
    assert not oversized, "\n".join(oversized)
