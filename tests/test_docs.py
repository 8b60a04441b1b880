"""The documentation site builds with ``mkdocs build --strict`` (warnings are errors: a broken
link, a page missing from the nav, a docstring mkdocstrings cannot read), and its API reference
holds the package's docstrings."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_docs_build_strictly_with_the_api_reference(tmp_path):
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(site)],
        cwd=ROOT, capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    solvers = (site / "api" / "solvers" / "index.html").read_text()
    assert "lockstep" in solvers and 'id="jacobian_ik.solvers.method_matrix"' in solvers
    assert "error-scaled" in (site / "solver" / "index.html").read_text()
    for page in ("getting-started", "environments", "selector", "benchmarks", "reproduction"):
        assert (site / page / "index.html").is_file()


def test_the_readme_links_resolve():
    """Every relative link of the README names a file of the repository (the docs pages)."""
    import re

    text = (ROOT / "README.md").read_text()
    links = [t for t in re.findall(r"\]\(([^)#]+)", text) if not t.startswith("http")]
    assert links, "the README links to the docs"
    for target in links:
        assert (ROOT / target).exists(), target
