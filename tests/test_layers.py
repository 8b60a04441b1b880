"""The import map of docs/development.md, enforced: an import that runs back up a layer, between
the two env wings other than through ``envs/common/``, from a library module of ``train/`` into
the command line, or around a circle inside ``train/`` fails here.

Every ``import`` and ``from ... import`` of every module is read from its syntax tree (those
inside functions and ``TYPE_CHECKING`` blocks too: a lazy import is still a dependency), resolved
to the absolute ``jacobian_ik.*`` module it names and checked against the rules. The checker is
itself tested on a small tree with one bad import of each kind, so that these tests can fail.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The package's folders in layer order: a module may import its own layer and those before it.
LAYERS = ("models", "solvers", "envs", "train")
#: The env wings: each may import ``envs.common`` (and the layers below), never the other wing.
WINGS = ("envs.reach", "envs.select")
#: The top of train/: the command line. Nothing else in train/ imports it.
CLI = ("train.cli", "train.commands", "train._entry")
#: Libraries only train/ imports (the training stack: torch and what sits on it).
TRAIN_ONLY = ("torch", "stable_baselines3", "sb3_contrib", "ray", "sklearn", "tensorboard")


def module_name(root: Path, path: Path) -> str:
    """``envs/reach/core.py`` -> ``envs.reach.core`` (``__init__.py`` names its package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(root: Path, path: Path) -> Iterable[tuple[int, str]]:
    """(line, imported module without the ``jacobian_ik.`` prefix) of every import of the
    package's own modules in ``path``: ``import`` and ``from ... import`` statements, and the
    module of a string naming one (``"jacobian_ik.envs.reach.env:ReachEnv"``, as gym entry
    points and ``importlib.import_module`` take them)."""
    name = module_name(root, path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("jacobian_ik."):
                    yield node.lineno, alias.name.removeprefix("jacobian_ik.")
        elif isinstance(node, ast.ImportFrom):
            yield from _from_import(root, package, node)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            named = _NAMED.match(node.value)
            if named:
                yield node.lineno, named.group(1)


#: A string naming a module of the package (optionally ``:attribute``).
_NAMED = re.compile(r"^jacobian_ik\.([A-Za-z_][\w.]*?)(?::[\w.]+)?$")


def _from_import(root: Path, package: str, node: ast.ImportFrom) -> Iterable[tuple[int, str]]:
    """The modules ``from X import a, b`` names: ``X.a`` where that is a module, else ``X``
    (``X`` empty, the namespace's top: ``a`` itself, a layer)."""
    if node.level:
        base = package.split(".") if package else []
        base = base[: len(base) - (node.level - 1)]
        target = ".".join([*base, node.module] if node.module else base)
    elif node.module == "jacobian_ik":
        target = ""
    elif node.module and node.module.startswith("jacobian_ik."):
        target = node.module.removeprefix("jacobian_ik.")
    else:
        return
    for alias in node.names:  # ``from . import rules``: the submodule rules
        sub = f"{target}.{alias.name}" if target else alias.name
        yield node.lineno, sub if not target or _is_module(root, sub) else target


def third_party(path: Path) -> Iterable[tuple[int, str]]:
    """(line, top-level distribution module) of every absolute import of ``path``."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, a.name.split(".")[0]) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            yield node.lineno, node.module.split(".")[0]


def _is_module(root: Path, name: str) -> bool:
    path = root.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _layer(name: str) -> int:
    top = name.split(".")[0]
    return LAYERS.index(top) if top in LAYERS else -1


def violations(root: Path) -> list[str]:
    """Every import of the tree at ``root`` (folders :data:`LAYERS`) that breaks a rule."""
    found: list[str] = []
    graph: dict[str, set[str]] = {}
    for folder in LAYERS:
        for path in sorted((root / folder).rglob("*.py")):
            name = module_name(root, path)
            for line, target in imports(root, path):
                where = f"{path.relative_to(root)}:{line} imports {target}"
                rule = _rule(name, target)
                if rule:
                    found.append(f"{where}: {rule}")
                if _within(name, "train") and _within(target, "train") and target != name:
                    graph.setdefault(name, set()).add(target)
            if not _within(name, "train"):
                found += [
                    f"{path.relative_to(root)}:{line} imports {lib}: only train/ imports it"
                    for line, lib in third_party(path)
                    if lib in TRAIN_ONLY
                ]
    found += [f"import circle in train/: {' -> '.join(c)}" for c in _circles(graph)]
    return found


def _rule(name: str, target: str) -> str | None:
    """The rule ``name`` importing ``target`` breaks, or None."""
    if _layer(target) > _layer(name):
        return "runs back up a layer (models -> solvers -> envs -> train)"
    if _within(name, "solvers") and not _within(name, "solvers.paper"):
        if _within(target, "solvers.paper"):
            return "the solver library imports the paper study above it"
    for wing in WINGS:
        others = [w for w in WINGS if w != wing]
        if _within(name, wing) and any(_within(target, o) for o in others):
            return "crosses between the env wings (only envs.common is shared)"
    if _within(name, "envs.common") and any(_within(target, w) for w in WINGS):
        return "envs.common imports a wing above it"
    if _within(name, "train") and not any(_within(name, c) for c in CLI):
        if any(_within(target, c) for c in CLI):
            return "a library module of train/ imports the command line"
    return None


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle through each strongly connected part of ``graph`` with a cycle (a package's
    ``__init__`` importing its own modules is not a circle: edges into a parent package of the
    importer are left out)."""
    edges = {a: {b for b in bs if not _within(a, b)} for a, bs in graph.items()}
    cycles: list[list[str]] = []
    seen: set[str] = set()
    for start in sorted(edges):
        if start in seen:
            continue
        stack: list[tuple[str, list[str]]] = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in sorted(edges.get(node, ())):
                if nxt == start:
                    cycles.append([*path, start])
                    seen.update(path)
                    stack.clear()
                    break
                if nxt not in path:
                    stack.append((nxt, [*path, nxt]))
    return cycles


def test_the_package_keeps_its_import_map() -> None:
    """No import of the package breaks the map of docs/development.md."""
    assert violations(ROOT) == []


def test_every_env_module_lives_in_a_wing_or_the_hall() -> None:
    """envs/ itself holds only ``__init__.py`` (the registry); its folders are ``common/``
    and the two wings."""
    envs = ROOT / "envs"
    assert [p.name for p in envs.glob("*.py")] == ["__init__.py"]
    folders = {p.name for p in envs.iterdir() if p.is_dir() and p.name != "__pycache__"}
    assert folders == {"common", *(w.split(".")[1] for w in WINGS)}
    assert all(list((envs / f).glob("*.py")) for f in folders)


def test_the_benchmarks_use_the_library_not_the_command_line() -> None:
    """The benchmarks are scripts over the library: none imports ``train/cli.py`` or
    ``train/commands/`` (a command is run as a command, in a subprocess, where one is needed)."""
    found = [
        f"{path.relative_to(ROOT)}:{line} imports {target}"
        for path in sorted((ROOT / "benchmarks").rglob("*.py"))
        for line, target in imports(ROOT, path)
        if any(_within(target, c) for c in CLI)
    ]
    assert found == []


def _tree(tmp: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = tmp / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return tmp


GOOD = {
    "models/__init__.py": "",
    "models/robot.py": "import numpy\n",
    "solvers/__init__.py": "from ..models import robot\n",
    "solvers/paper/__init__.py": "from .. import kernel\n",
    "solvers/kernel.py": "",
    "envs/__init__.py": "from .reach import env\nfrom .select import env as e2\n",
    "envs/common/__init__.py": "from ...solvers import kernel\n",
    "envs/reach/__init__.py": "",
    "envs/reach/env.py": "from ..common import checks\n",
    "envs/select/__init__.py": "",
    "envs/select/env.py": "from jacobian_ik.envs.common import checks\n",
    "envs/common/checks.py": "",
    "train/__init__.py": "",
    "train/runs.py": "from ..envs import reach\nimport torch\n",
    "train/training.py": "from .runs import x\n",
    "train/cli.py": "from .commands import train\n",
    "train/commands/__init__.py": "",
    "train/commands/train.py": "from ..training import t\nfrom .. import runs\n",
}


def test_the_checker_passes_a_tree_that_keeps_the_map(tmp_path: Path) -> None:
    assert violations(_tree(tmp_path, GOOD)) == []


@pytest.mark.parametrize(
    ("rel", "text", "rule"),
    [
        ("models/robot.py", "from ..solvers import kernel\n", "back up a layer"),
        ("solvers/kernel.py", "from jacobian_ik.envs import common\n", "back up a layer"),
        ("envs/common/checks.py", "from ...train import runs\n", "back up a layer"),
        ("solvers/kernel.py", "from .paper import x\n", "paper study"),
        ("envs/reach/env.py", "from ..select import env\n", "env wings"),
        ("envs/select/env.py", "import jacobian_ik.envs.reach.env\n", "env wings"),
        ("envs/common/checks.py", "from ..reach import env\n", "wing above it"),
        ("train/runs.py", "from .commands import train\n", "command line"),
        ("train/training.py", "def f():\n    from .cli import main\n", "command line"),
        ("train/runs.py", "from .training import t\n", "import circle"),
        ("models/robot.py", "from .. import solvers\n", "back up a layer"),
        ("envs/common/checks.py", "from ... import train\n", "back up a layer"),
        ("models/robot.py", "from jacobian_ik import train\n", "back up a layer"),
        ("envs/reach/env.py", "X = 'jacobian_ik.envs.select.env:MethodSelectEnv'\n", "env wings"),
        ("solvers/kernel.py", "import torch\n", "only train/"),
        ("envs/common/checks.py", "from stable_baselines3 import PPO\n", "only train/"),
    ],
)
def test_the_checker_finds_each_kind_of_bad_import(
    tmp_path: Path, rel: str, text: str, rule: str
) -> None:
    """One bad import of each kind (module level, lazy, relative, absolute) is reported."""
    files = dict(GOOD)
    files[rel] = files[rel] + text
    found = violations(_tree(tmp_path, files))
    assert found and rule in found[0], found  # (an import of the CLI also closes a circle)
