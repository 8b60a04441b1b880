"""train/'s imports go one way: no import circle, and no library module imports the command line."""

from __future__ import annotations

import ast
from pathlib import Path

TRAIN = Path(__file__).resolve().parents[1] / "train"


def _modules() -> dict[str, Path]:
    found = {}
    for path in TRAIN.rglob("*.py"):
        parts = path.relative_to(TRAIN).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The train/ modules ``name`` imports (relatively, anywhere in the file: lazy ones too)."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom) or not node.level:
            continue
        if node.level - 1 > len(package):
            continue  # outside train/ (models, solvers, envs)
        base = package[: len(package) - (node.level - 1)]
        module = [*base, *(node.module.split(".") if node.module else [])]
        candidates = [".".join(module)] + [".".join([*module, a.name]) for a in node.names]
        found |= {c for c in candidates if c in known and c}
    return found - {name}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, set(modules)) for name, path in modules.items()}


def _is_cli(name: str) -> bool:
    return name == "cli" or name == "commands" or name.startswith("commands.")


def test_no_library_module_imports_the_command_line() -> None:
    """Commands import the library, never the reverse: no module outside cli.py and commands/
    imports either."""
    graph = _graph()
    assert "configs" in graph and "commands.train" in graph  # (the graph was found)
    bad = {n: sorted(m for m in out if _is_cli(m)) for n, out in graph.items() if not _is_cli(n)}
    assert {n: m for n, m in bad.items() if m} == {}


def test_the_library_has_no_import_circle() -> None:
    """The library modules of train/ (cli.py and commands/ aside) import each other without a
    cycle."""
    graph = {n: {m for m in out if not _is_cli(m)} for n, out in _graph().items() if not _is_cli(n)}
    done: set[str] = set()

    def visit(node: str, path: list[str]) -> None:
        for nxt in sorted(graph[node]):
            assert nxt not in path, " -> ".join([*path[path.index(nxt) :], nxt])
            if nxt not in done:
                visit(nxt, [*path, nxt])
        done.add(node)

    for node in sorted(graph):
        visit(node, [node])
    assert len(done) == len(graph)
