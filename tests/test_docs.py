"""The README's Python examples and the docstring examples run, and print what they claim."""

from __future__ import annotations

import doctest
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = {"models": "jacobian_ik.models", "solvers": "jacobian_ik.solvers"}
PACKAGE |= {"envs": "jacobian_ik.envs", "train": "jacobian_ik.train"}


def _readme_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def _claims(block: str) -> list[str]:
    """The ``# comment`` after each ``print(...)`` line: what the README says it prints."""
    return [m.group(1).strip() for m in re.finditer(r"^print\(.*\)\s+#\s*(.+)$", block, re.M)]


@pytest.mark.parametrize("index", range(len(_readme_blocks())))
def test_readme_python_examples_run_and_print_their_claims(index: int) -> None:
    """Each ```python block of the README runs, and every ``print(...)  # text`` line prints a
    line that starts with the claimed words (numbers compared to the precision shown)."""
    block = _readme_blocks()[index]
    # a fresh interpreter in the repository's root per block: examples may register robots
    done = subprocess.run(
        [sys.executable, "-c", block], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    printed = done.stdout.splitlines()
    claims = _claims(block)
    assert len(printed) >= len(claims)
    for claim, line in zip(claims, printed):
        _assert_same_words(claim, line)


def _assert_same_words(claim: str, line: str) -> None:
    for want, got in zip(claim.split(), line.split()):
        try:
            w, g = float(want), float(got)
        except ValueError:
            assert want == got, (claim, line)
            continue
        mantissa, _, exponent = want.lower().partition("e")
        decimals = len(mantissa.partition(".")[2])
        unit = 10.0 ** (int(exponent or 0) - decimals)  # one unit of the last digit shown
        assert abs(w - g) <= 0.5 * unit * (1 + 1e-9), (claim, line)


def _modules() -> list[str]:
    names = []
    for folder, package in PACKAGE.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            if ">>>" not in path.read_text():
                continue
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            names.append(".".join([package, *parts]))
    return names


@pytest.mark.parametrize("module", _modules())
def test_docstring_examples(module: str) -> None:
    """The ``>>>`` examples of every package docstring give the output they show."""
    result = doctest.testmod(
        importlib.import_module(module),
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
        verbose=False,
    )
    assert result.attempted > 0 and result.failed == 0
