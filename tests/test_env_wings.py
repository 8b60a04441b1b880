"""The envs' layout: two wings (reach, select) over a common hall, imports going one way."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ENVS = Path(__file__).resolve().parents[1] / "envs"
WINGS = ("common", "reach", "select")


def _imports(path: Path) -> set[str]:
    """The absolute ``jacobian_ik`` modules a file of envs/ imports (relative ones resolved)."""
    parts = ["jacobian_ik", "envs", *path.relative_to(ENVS).with_suffix("").parts]
    package = parts[:-1]  # (of a module and of a package's __init__ alike)
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *(node.module.split(".") if node.module else [])])
            found.add(module)
            found |= {f"{module}.{alias.name}" for alias in node.names}
    return {name for name in found if name.startswith("jacobian_ik")}


def _modules(wing: str) -> list[Path]:
    return sorted((ENVS / wing).glob("*.py"))


def test_envs_top_level_holds_only_the_registry():
    """Every env module lives in a wing; envs/ itself has only ``__init__.py``."""
    assert [p.name for p in ENVS.glob("*.py")] == ["__init__.py"]
    assert {p.name for p in ENVS.iterdir() if p.is_dir() and p.name != "__pycache__"} == set(WINGS)


@pytest.mark.parametrize("wing", WINGS)
def test_imports_go_one_way(wing: str):
    """common/ imports neither wing, reach/ and select/ never import each other, and no env
    module imports the paper study or train/."""
    others = {"common": ("reach", "select"), "reach": ("select",), "select": ("reach",)}[wing]
    banned = [f"jacobian_ik.envs.{other}" for other in others]
    banned += ["jacobian_ik.solvers.paper", "jacobian_ik.train"]
    bad = [
        f"{path.name}: {name}"
        for path in _modules(wing)
        for name in _imports(path)
        if any(name == b or name.startswith(b + ".") for b in banned)
    ]
    assert not bad, bad
    assert _modules(wing), f"envs/{wing}/ has no module"


def test_the_import_reader_sees_relative_imports():
    """(The check above can fail:) the reader resolves ``from ..common.x import y``."""
    names = _imports(ENVS / "reach" / "vector.py")
    assert "jacobian_ik.envs.common.vector" in names
    assert "jacobian_ik.envs.reach.env" in names
    assert "jacobian_ik.models" in names
