"""House rules that a linter does not check: short functions in the package."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ("models", "solvers", "envs", "train")

#: Longest function body allowed, in lines of code (blank lines and the docstring not counted).
MAX_LINES = 60


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef, source: list[str]) -> int:
    body = node.body
    first = body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and len(body) > 1:
        start = body[1].lineno
    else:
        start = first.lineno
    end = node.end_lineno or node.lineno
    return sum(1 for line in source[start - 1 : end] if line.strip())


def _functions(path: Path):
    text = path.read_text()
    source = text.splitlines()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node.name, node.lineno, _code_lines(node, source)


@pytest.mark.parametrize("folder", PACKAGE)
def test_no_function_over_sixty_lines(folder: str) -> None:
    """Every function of the package has at most 60 lines of code (docstring excluded)."""
    long = [
        f"{path.relative_to(ROOT)}:{line} {name}: {count} lines"
        for path in sorted((ROOT / folder).rglob("*.py"))
        for name, line, count in _functions(path)
        if count > MAX_LINES
    ]
    assert not long, "\n".join(long)
