"""What a new user meets first: the licence, ``python -m jacobian_ik``, the installed example
arms, and documentation that speaks to a user rather than to the project's own history."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jacobian_ik.models import example_arms, load

ROOT = Path(__file__).resolve().parents[1]

#: Phrases of a development log: an issue number or "this round" / "previous round".
NOTEBOOK = re.compile(r"\bissues?\s+#?[1-9][0-9]?\b|\b(this|previous|last|next) round\b", re.I)

#: The user-facing pages: the README and every Markdown file of the documentation.
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _without_code(text: str) -> str:
    """Markdown prose: fenced code blocks removed (a command's printed output is not prose)."""
    return re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)


def test_the_license_file_is_the_license_pyproject_declares():
    """LICENSE exists and holds the MIT text pyproject.toml's `license = "MIT"` names."""
    declared = re.search(r'^license = "([^"]+)"$', (ROOT / "pyproject.toml").read_text(), re.M)
    assert declared is not None and declared.group(1) == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert "Permission is hereby granted, free of charge" in text
    assert re.search(r"Copyright \(c\) 20\d\d jacobian-ik developers", text)


def test_python_dash_m_jacobian_ik_runs_the_command_line(tmp_path):
    """`python -m jacobian_ik --help` exits 0 from any directory; an unknown command exits 2."""
    env = {**os.environ, "MUJOCO_GL": "egl"}
    done = subprocess.run(
        [sys.executable, "-m", "jacobian_ik", "--help"],
        cwd=tmp_path, capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("usage: jacobian-ik")
    bad = subprocess.run(
        [sys.executable, "-m", "jacobian_ik", "no-such-command"],
        cwd=tmp_path, capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert bad.returncode == 2, bad.stderr[-2000:]


def test_example_arms_lists_every_shipped_file():
    """example_arms() gives each models/examples/ MJCF and URDF file's installed absolute path."""
    arms = example_arms()
    shipped = sorted((ROOT / "models" / "examples").glob("*.xml")) + sorted(
        (ROOT / "models" / "examples").glob("*.urdf")
    )
    assert len(arms) == len(shipped) >= 2
    assert sorted(p.name for p in arms.values()) == sorted(p.name for p in shipped)
    for path in arms.values():  # the installed copy holds the repository's file
        assert path.read_bytes() == (ROOT / "models" / "examples" / path.name).read_bytes()
    assert list(arms) == sorted(arms)
    assert all(p.is_absolute() and p.is_file() for p in arms.values())
    assert "ur5e_urdf" in arms and arms["ur5e_urdf"].suffix == ".urdf"


@pytest.mark.parametrize("name", sorted(example_arms()))
def test_each_example_arm_loads_from_its_installed_path(name, tmp_path, monkeypatch):
    """Each example arm loads by its example_arms() path from any directory, finite FK at home."""
    monkeypatch.chdir(tmp_path)
    path = example_arms()[name]
    robot = load(path, body="tool0") if path.suffix == ".urdf" else load(path)
    x = robot.fk(robot.home)
    assert x.shape == (robot.m,) and np.isfinite(x).all()


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_user_pages_do_not_read_as_a_development_log(page):
    """No README or docs page names an issue number or "this round": history is the CHANGELOG's."""
    found = [m.group(0) for m in NOTEBOOK.finditer(_without_code(page.read_text()))]
    assert not found, f"{page.relative_to(ROOT)}: {found}"


def test_the_notebook_pattern_catches_what_it_is_for():
    """The pattern matches the phrases it is meant to catch and not their ordinary uses."""
    for bad in ("issue 13's targets", "Issue 9", "issues 13", "this round", "the previous round"):
        assert NOTEBOOK.search(bad), bad
    for fine in ("one round of five", "per round", "issue", "GitHub issue tracker", "round 3"):
        assert not NOTEBOOK.search(fine), fine


def test_the_example_arms_docstring_example_runs():
    """The usage example in jacobian_ik.models.arm_files' docstring runs as written."""
    import doctest

    from jacobian_ik.models import arm_files

    result = doctest.testmod(arm_files)
    assert result.attempted >= 4 and result.failed == 0
