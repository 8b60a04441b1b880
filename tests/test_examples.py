"""The documentation's examples run and print what they say: every ``python`` block of the README
and of the docs pages is executed, and each ``print(...)  # expected`` line must print the
expected words (numbers to the digits shown); the docstring examples run as doctests."""

from __future__ import annotations

import contextlib
import doctest
import importlib
import io
import re
from pathlib import Path

import pytest
from support import forget_robot

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```python\n(.*?)```", re.DOTALL)


def _blocks() -> list[tuple[str, int, str]]:
    found = []
    for page in PAGES:
        for k, match in enumerate(BLOCK.finditer(page.read_text())):
            found.append((page.name, k, match.group(1)))
    return found


def _same(printed: str, expected: str) -> bool:
    """Token by token; a number matches to the precision it is written with."""
    got, want = printed.split(), expected.split()
    if len(got) != len(want):
        return False
    for g, w in zip(got, want):
        try:
            wv, gv = float(w), float(g)
        except ValueError:
            if g != w:
                return False
            continue
        digits = len(re.sub(r"[^0-9]", "", w.split("e")[0]).lstrip("0")) or 1
        if abs(gv - wv) > 0.5 * 10 ** (-digits + 1) * max(abs(wv), 1e-300) * 1.0001:
            return False
    return True


@pytest.mark.parametrize(("page", "index", "code"), _blocks(), ids=lambda v: str(v)[:20])
def test_every_python_example_runs_and_prints_what_it_says(
    monkeypatch, page: str, index: int, code: str
):
    """(Run from the repository root, as a reader would; a robot an example registers is
    forgotten afterwards, env ids included, so the examples leave the registries as they found
    them.)"""
    from jacobian_ik.models import ROBOTS

    monkeypatch.chdir(ROOT)
    monkeypatch.setattr("sys.path", list(__import__("sys").path))
    before = set(ROBOTS)
    expected = [
        line.split("#", 1)[1].strip()
        for line in code.splitlines()
        if line.lstrip().startswith("print(") and "#" in line
    ]
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"{page}[{index}]", "exec"), {"__name__": "__example__"})
    finally:
        for name in set(ROBOTS) - before:
            forget_robot(name)
    printed = out.getvalue().splitlines()
    for want in expected:
        assert any(_same(line, want) for line in printed), (want, printed)


DOCTEST_MODULES = [
    "jacobian_ik.models",
    "jacobian_ik.models.registry",
    "jacobian_ik.solvers",
    "jacobian_ik.envs",
    "jacobian_ik.envs.reach.wrappers",
    "jacobian_ik.envs.reach.policy",
]


@pytest.mark.parametrize("name", DOCTEST_MODULES)
def test_docstring_examples(name: str):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
