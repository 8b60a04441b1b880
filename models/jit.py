"""The numba machinery: lazy compilation (:func:`lazy_njit`), numba's cache kept in step with the
sources, the compiled kinematics' one signature, and how a robot's compiled kinematics are found.

Each robot with closed-form kinematics has a ``compiled.py`` next to its numpy
``kinematics.py`` (the reference; the tests compare both) holding ``fkj(par, q, x, J)``, which
writes ``k(q)`` into ``x (m,)`` and ``J(q)`` into ``J (m, n)``, compiled with the one signature
:data:`FKJ_SIG`, and ``kernel(robot) -> (fkj, params)``. The robot's spec names that module
(:attr:`RobotSpec.compiled`); :func:`kernel_spec` imports it lazily, so nothing here switches on
robot names.

Passing ``fkj`` to a compiled driver: a dispatcher handed over from Python as a
``types.FunctionType`` argument is unboxed by Python code on every call (about 30 us, 10 us for a
``cfunc``, measured here), more than one env step or a small solve costs. The drivers therefore
take :data:`FKJ_ADDRESS`, the pair of machine addresses of ``fkj`` (:func:`address`, an integer
tuple that unboxes in nanoseconds), and turn it back into the first-class function
``types.FunctionType(FKJ_SIG)`` with :func:`as_fkj`. Their explicit signatures make numba's
cache hit in every process; the indirect call costs a few nanoseconds.
"""

from __future__ import annotations

import importlib
import os
import sys
import threading
import weakref
from typing import Any

import numpy as np

from .robot import Robot

__all__ = [
    "AVAILABLE",
    "COMPILED_BACKENDS",
    "FKJ_ADDRESS",
    "FKJ_SIG",
    "FKJ_TYPE",
    "address",
    "fast_fk",
    "kernel_spec",
]

try:  # numba is a regular dependency, but the numpy paths must keep working without it
    import numba as nb

    #: True when the compiled paths can be used (set JACOBIAN_IK_DISABLE_NUMBA=1 to turn them off).
    AVAILABLE = os.environ.get("JACOBIAN_IK_DISABLE_NUMBA", "") == ""
except ImportError:  # pragma: no cover - exercised only where numba is missing
    nb = None
    AVAILABLE = False

#: The folders whose code the compiled kernels are built from (a kernel inlines functions of
#: other modules: the solver's drivers in ``solvers/kernel.py`` those of ``kernel_methods.py``,
#: ``limits.py``, ``restarts.py``, the robots' ``fkj`` of ``models/``).
KERNEL_FOLDERS = ("models", "solvers", "envs")


def _kernel_roots() -> tuple[str, ...]:
    base = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return tuple(os.path.join(base, name) + os.sep for name in KERNEL_FOLDERS)


_SOURCES_STAMP: list[bytes] = []


def stamp_of(roots: tuple[str, ...]) -> bytes:
    """SHA-256 over the relative path and content of every ``.py`` file under ``roots``."""
    import hashlib

    digest = hashlib.sha256()
    for root in roots:
        for folder, dirs, files in sorted(os.walk(root)):
            dirs.sort()
            for name in sorted(f for f in files if f.endswith(".py")):
                path = os.path.join(folder, name)
                digest.update(os.path.relpath(path, os.path.dirname(root.rstrip(os.sep))).encode())
                with open(path, "rb") as handle:
                    digest.update(hashlib.sha256(handle.read()).digest())
    return digest.digest()


def sources_stamp() -> bytes:
    """:func:`stamp_of` the package's :data:`KERNEL_FOLDERS` (computed once per process)."""
    if not _SOURCES_STAMP:
        _SOURCES_STAMP.append(stamp_of(_kernel_roots()))
    return _SOURCES_STAMP[0]


def _install_cache_stamp() -> None:
    """Make numba's on-disk cache of this package's kernels depend on all their sources.

    Numba keys a cached function by the content of its own file only, so a kernel that inlines
    a function of another module (most of ours do) was loaded stale from the cache after that
    module changed: an upgrade or a ``git pull`` that changed only ``kernel_methods.py`` ran the
    old arithmetic. Here numba's own locators (``NUMBA_CACHE_DIR``, ``__pycache__``, the
    user-wide directory, in numba's order) are put first in a variant, for files of
    :data:`KERNEL_FOLDERS` only, whose source stamp also holds :func:`sources_stamp`: any change
    of those sources recompiles every kernel once. (Reads numba internals; where they differ,
    nothing is changed.)
    """
    try:
        from numba.core import caching

        bases = (
            caching.UserProvidedCacheLocator,
            caching.InTreeCacheLocator,
            caching.UserWideCacheLocator,
        )
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
        classes = impl._locator_classes
    except (ImportError, AttributeError):  # pragma: no cover - another numba's internals
        return
    roots = _kernel_roots()

    def variant(base: Any) -> Any:
        class PackageLocator(base):
            @classmethod
            def from_function(cls, py_func: Any, py_file: str) -> Any:
                if not os.path.abspath(py_file).startswith(roots):
                    return None
                return super().from_function(py_func, py_file)

            def get_source_stamp(self) -> Any:
                return (super().get_source_stamp(), sources_stamp())

        PackageLocator.__name__ = PackageLocator.__qualname__ = f"Package{base.__name__}"
        return PackageLocator

    if not any(getattr(c, "__name__", "").startswith("Package") for c in classes):
        classes[:0] = [variant(base) for base in bases]


if nb is not None:
    _install_cache_stamp()


#: Backends whose kinematics the compiled kernels may replace: the closed forms of the built-in
#: robots and the serial chain read from a file's model (:mod:`.chain`); never ``"mujoco"``,
#: which is the cross-check.
COMPILED_BACKENDS = ("analytic", "chain")


#: Said once on stderr when a kernel is not in numba's on-disk cache and must be compiled.
NOTICE = "jacobian-ik: compiling the numba kernels (first run only; cached for later runs) ..."

_NOTICE_LOCK = threading.Lock()
_NOTICED = [False]


class LazyKernel:
    """A numba function with an explicit signature, compiled (or loaded from numba's on-disk
    cache) on its first use instead of at import, so that a command compiles only the kernels
    it runs. When numba's cache has nothing for it, :data:`NOTICE` is printed once per process
    on stderr (after an install, or a change of the source; later runs load the cache). Calls
    and attributes go to the compiled dispatcher (:attr:`dispatcher`).
    """

    def __init__(self, py_func: Any, signature: Any, options: dict[str, Any]) -> None:
        self.py_func = py_func
        self.signature = signature
        self.options = options
        self._dispatcher: Any = None
        self._lock = threading.Lock()
        self.__name__ = py_func.__name__
        self.__doc__ = py_func.__doc__

    @property
    def dispatcher(self) -> Any:
        """The compiled numba dispatcher (compiled on the first access)."""
        found = self._dispatcher
        if found is None:
            with self._lock:
                if self._dispatcher is None:
                    self._dispatcher = _compile(self.py_func, self.signature, self.options)
                found = self._dispatcher
        return found

    def __call__(self, *args: Any) -> Any:
        return self.dispatcher(*args)

    def __reduce__(self) -> tuple[Any, tuple[str, str]]:
        """Pickled by name (a compiled function holds machine addresses of one process)."""
        return _by_name, (self.py_func.__module__, self.py_func.__qualname__)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.dispatcher, name)


def _by_name(module: str, name: str) -> Any:
    """The :class:`LazyKernel` ``module.name`` (unpickling)."""
    return getattr(importlib.import_module(module), name)


def _compile(py_func: Any, signature: Any, options: dict[str, Any]) -> Any:
    """``nb.njit(signature, **options)(py_func)``, saying so on stderr (:data:`NOTICE`) when
    numba's on-disk cache has nothing for the function (a first run, or its source changed):
    a cache hit only loads it."""
    compiled = nb.njit(**options)(py_func)  # lazy: nothing compiles yet
    if options.get("cache") and not _cached(compiled):
        with _NOTICE_LOCK:
            if not _NOTICED[0]:
                _NOTICED[0] = True
                print(NOTICE, file=sys.stderr, flush=True)
    compiled.compile(signature)
    compiled.disable_compile()  # the one signature, as an eager njit(signature)
    return compiled


def _cached(compiled: Any) -> bool:
    """True if numba's cache index for ``compiled`` exists and matches its source (numba's own
    check: an index whose source stamp differs loads as empty). Reads numba internals; where they
    differ, True (no notice)."""
    try:
        return bool(compiled._cache._cache_file._load_index())
    except Exception:  # pragma: no cover - another numba version's internals
        return True


def lazy_njit(signature: Any, **options: Any) -> Any:
    """``@nb.njit(signature, **options)``, compiled on first use (:class:`LazyKernel`)."""

    def wrap(py_func: Any) -> LazyKernel:
        return LazyKernel(py_func, signature, options)

    return wrap


def dispatcher(fn: Any) -> Any:
    """The numba dispatcher of ``fn`` (a :class:`LazyKernel` compiles here)."""
    return fn.dispatcher if isinstance(fn, LazyKernel) else fn


#: :func:`kernel_spec` of every robot asked so far (by identity; entries go with their robot).
_KERNEL_SPECS: weakref.WeakKeyDictionary[Robot, tuple[Any, np.ndarray] | None] = (
    weakref.WeakKeyDictionary()
)


def kernel_spec(robot: Robot) -> tuple[Any, np.ndarray] | None:
    """``(fkj, params)`` of the compiled kinematics for ``robot``, or None if there is none.

    None for the MuJoCo backend, for a robot whose spec names no compiled module, and when
    numba is off (:data:`AVAILABLE`). The result is cached per robot object (a weak
    reference: the cache does not keep a robot alive).
    """
    if robot in _KERNEL_SPECS:
        return _KERNEL_SPECS[robot]
    module = robot.spec.compiled
    spec = None
    if AVAILABLE and robot.backend in COMPILED_BACKENDS and module is not None:
        fkj, params = importlib.import_module(module).kernel(robot)
        spec = fkj, np.ascontiguousarray(params, dtype=np.float64)
    _KERNEL_SPECS[robot] = spec
    return spec


if nb is not None:
    from numba import types
    from numba.core import cgutils
    from numba.experimental.function_type import _get_jit_address, _get_wrapper_address
    from numba.extending import intrinsic

    _VECTOR = types.float64[::1]

    #: The one signature of every robot's ``fkj(par, q, x, J)``: parameters (p,), joints (n,),
    #: task position out (m,), Jacobian out (m, n).
    FKJ_SIG = types.void(_VECTOR, _VECTOR, _VECTOR, types.float64[:, ::1])

    #: ``fkj`` as a first-class function type inside compiled code.
    FKJ_TYPE = types.FunctionType(FKJ_SIG)

    #: Numba type of :func:`address`'s result, the drivers' fk argument.
    FKJ_ADDRESS = types.UniTuple(types.intp, 2)

    _ADDRESSES: dict[Any, tuple[int, int]] = {}

    def address(fkj: Any) -> tuple[int, int]:
        """The (C wrapper, numba entry) addresses of the compiled ``fkj`` (cached per process)."""
        found = _ADDRESSES.get(fkj)
        if found is None:
            compiled = dispatcher(fkj)
            found = _ADDRESSES[fkj] = (
                _get_wrapper_address(compiled, FKJ_SIG),
                _get_jit_address(compiled, FKJ_SIG),
            )
        return found

    @intrinsic
    def as_fkj(typingctx: Any, addresses: Any) -> Any:
        """The first-class function ``FKJ_TYPE`` at ``addresses`` (from :func:`address`)."""

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            c_addr = builder.extract_value(args[0], 0)
            jit_addr = builder.extract_value(args[0], 1)
            voidptr = context.get_value_type(types.voidptr)
            fn = cgutils.create_struct_proxy(FKJ_TYPE)(context, builder)
            fn.c_addr = builder.inttoptr(c_addr, voidptr)
            fn.py_addr = cgutils.get_null_value(voidptr)  # never boxed back to Python
            fn.jit_addr = builder.inttoptr(jit_addr, voidptr)
            return fn._getvalue()

        return FKJ_TYPE(FKJ_ADDRESS), codegen

    @lazy_njit((FKJ_ADDRESS, _VECTOR, types.float64[:, ::1], types.int64), cache=True)
    def fk_rows(fk_address, par, q, m):
        """k(q) ``(N, m)`` for configurations ``q (N, n)`` (each row through ``fkj``)."""
        fkj = as_fkj(fk_address)
        k, n = q.shape
        out = np.empty((k, m))
        jac = np.empty((m, n))
        for i in range(k):
            fkj(par, q[i], out[i], jac)
        return out


if nb is not None:

    @lazy_njit((FKJ_ADDRESS, _VECTOR, types.float64[:, ::1], types.int64, types.int64), cache=True)
    def fkj_rows(fk_address, par, q, g, m):
        """k(q) ``(N, g)`` and J(q) ``(N, m, n)`` for configurations ``q (N, n)``."""
        fkj = as_fkj(fk_address)
        k, n = q.shape
        out = np.empty((k, g))
        jac = np.empty((k, m, n))
        for i in range(k):
            fkj(par, q[i], out[i], jac[i])
        return out, jac


def fast_fk(robot: Robot, q: np.ndarray) -> np.ndarray:
    """k(q) ``(..., m)`` through the compiled kinematics where the robot has them (several
    times faster on large batches: the numpy models also build J), else ``robot.fk``; the two
    agree bit for bit (tested)."""
    spec = kernel_spec(robot)
    if spec is None:
        return robot.fk(q)
    q = robot.check_q(q)
    flat = np.require(q.reshape(-1, robot.n), np.float64, ["C", "W"])
    x = fk_rows(address(spec[0]), spec[1], flat, int(robot.goal_dim))
    return x.reshape(*q.shape[:-1], robot.goal_dim)
