"""The package has no import cycle, function-local imports included (built from the source with ast)."""

from __future__ import annotations

import ast
from pathlib import Path

import psdtrace

PACKAGE = Path(psdtrace.__file__).resolve().parent
SOURCE = Path(__file__).resolve().parents[2] / "python" / "psdtrace"
ROOT = SOURCE if SOURCE.is_dir() else PACKAGE


def _modules() -> dict[str, Path]:
    found = {}
    for path in ROOT.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(["psdtrace", *parts])] = path
    return found


def _resolve(module: str, package: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = package.split(".")[: len(package.split(".")) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph() -> dict[str, set[str]]:
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, package, node)
                targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
            for target in targets:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                # importing a submodule implies its parent packages; an edge to the package itself
                # (psdtrace) from inside it is the normal package import and not a cycle
                if target and target != name and not name.startswith(target + ".") and target != "psdtrace":
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for successor in sorted(graph[node]):
            if colour.get(successor) == 1:
                return stack[stack.index(successor):] + [successor]
            if successor not in colour:
                cycle = visit(successor)
                if cycle:
                    return cycle
        stack.pop()
        colour[node] = 2
        return None

    for node in sorted(graph):
        if node not in colour:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_library_does_not_import_the_command_line():
    graph = import_graph()
    offenders = sorted(name for name, targets in graph.items()
                       if not name.startswith(("psdtrace.commands", "psdtrace.cli", "psdtrace.__main__"))
                       and any(t.startswith("psdtrace.commands") or t == "psdtrace.cli" for t in targets))
    assert offenders == []
    for name, path in _modules().items():
        if name.startswith(("psdtrace.commands", "psdtrace.cli", "psdtrace.bench")):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
        imported |= {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module}
        assert "argparse" not in imported, f"{name} imports argparse"
