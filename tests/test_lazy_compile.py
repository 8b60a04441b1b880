"""Kernels compile on first use and say so when numba's cache has nothing for them."""

from __future__ import annotations

import importlib
import subprocess
import sys

import numba
import pytest

from jacobian_ik.models import jit

SOURCE = """
from jacobian_ik.models.jit import lazy_njit
import numba

@lazy_njit((numba.float64,), cache=True)
def twice(x):
    return 2.0 * x
"""


def _module(tmp_path, monkeypatch, name: str):
    (tmp_path / f"{name}.py").write_text(SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    return importlib.import_module(name)


def test_a_lazy_kernel_compiles_on_first_use_and_announces_a_cold_cache(
    tmp_path, capsys, monkeypatch
):
    """Importing compiles nothing; the first call compiles the one signature, prints the notice
    once on stderr (nothing cached yet) and caches it; a later process loads it silently."""
    monkeypatch.setattr(jit, "_NOTICED", [False])
    module = _module(tmp_path, monkeypatch, "lazy_probe")
    assert module.twice._dispatcher is None  # nothing compiled at import
    assert module.twice(3.0) == 6.0
    assert module.twice(4.0) == 8.0
    assert capsys.readouterr().err.count(jit.NOTICE) == 1
    assert list(module.twice.signatures) == [(numba.float64,)]
    with pytest.raises(TypeError):  # the explicit signature only, as an eager njit
        module.twice("x")
    script = (
        f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import lazy_probe;"
        "print(lazy_probe.twice(5.0))"
    )
    again = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert again.returncode == 0 and again.stdout.strip() == "10.0"
    assert jit.NOTICE not in again.stderr  # a cache hit says nothing


def test_importing_the_solvers_and_envs_compiles_no_driver():
    """The solver's drivers are lazy: importing jacobian_ik.solvers compiles none of them."""
    from jacobian_ik.solvers import kernel

    for name in ("_solve_serial", "_solve_parallel", "_restarts_serial", "_restarts_parallel"):
        assert isinstance(getattr(kernel, name), jit.LazyKernel), name


def test_a_change_to_any_kernel_source_invalidates_every_cached_kernel(tmp_path, monkeypatch):
    """numba keys a cached function by its own file alone, and the kernels inline functions of
    other modules (the solver's drivers those of kernel_methods.py): a change there loaded the
    old kernels from the cache. The package's kernels carry the stamp of all their sources."""
    import shutil

    from jacobian_ik.models import chain

    # the stamp follows any source of the three folders (a copy of the tree, one file changed)
    root = jit._kernel_roots()[0].rstrip("/").rsplit("/", 1)[0]
    for name in jit.KERNEL_FOLDERS:
        shutil.copytree(f"{root}/{name}", tmp_path / name, ignore=shutil.ignore_patterns("*.nb*"))
    roots = tuple(f"{tmp_path / name}/" for name in jit.KERNEL_FOLDERS)
    before = jit.stamp_of(roots)
    assert jit.stamp_of(roots) == before
    path = tmp_path / "solvers" / "kernel_methods.py"
    path.write_text(path.read_text() + "\n# changed\n")
    assert jit.stamp_of(roots) != before
    # ... and a package kernel's cache entry carries it: another stamp is a cache miss
    kernel = jit.dispatcher(chain.fkj)
    locator = kernel._cache._impl._locator
    assert locator.get_source_stamp()[1] == jit.sources_stamp()
    assert jit._cached(kernel)
    monkeypatch.setattr(jit, "_SOURCES_STAMP", [b"another tree"])
    assert not jit._cached(numba.njit(cache=True)(chain.fkj.py_func))  # (a new process)
