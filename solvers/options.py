"""The options of one :func:`jacobian_ik.solvers.solve` call, validated once for both engines."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from ..models import InvalidInputError
from ..models.checks import check_bool, check_int, check_positive
from . import rules
from .kernel_methods import METHOD_CODES, alpha_spec
from .methods import ALPHAS, SINGULAR_RTOL, TINY_TRACE, Method, get_method
from .step import check_step

__all__ = ["DEFAULT_METHOD", "ENGINES", "SolveOptions"]

#: The method ``solve`` uses when none is given.
DEFAULT_METHOD = "levenberg"

#: Implementations of the iteration: ``auto`` picks the compiled one where it applies.
ENGINES = ("auto", "numpy", "numba")

#: Defaults that depend on the step rule: (full step, bounded step).
DEFAULT_MAX_ITER = (500, 200_000)
DEFAULT_PATIENCE = (30, 20_000)


#: The largest ``max_iter`` accepted (a bounded step of 0.0005 crosses 50 km in it).
MAX_ITER_LIMIT = 100_000_000


def _positive(name: str, value: Any) -> float:
    """A positive finite real number (not a string, a bool or a complex number)."""
    return check_positive(name, value, math.inf)


def _count(name: str, value: Any, least: int, most: int | None = None) -> int:
    """An integer (an integral float is not one) in ``[least, most]``."""
    return check_int(name, value, least, most)


def _method(name: str, value: Any) -> Method:
    """The method named ``value``; the error names the parameter ``name``."""
    try:
        return get_method(value)
    except InvalidInputError as exc:
        raise InvalidInputError(f"`{name}`: {exc}") from None


def _seed(seed: Any) -> int | None:
    if seed is None:
        return None
    return _count("seed", seed, 0)


def _patience(patience: int | None, bounded: int, restarts: int) -> int:
    if patience is not None:
        return _count("patience", patience, 1)
    if restarts:  # a start that stops progressing is cheaper to replace than to wait on
        return min(DEFAULT_PATIENCE[bounded], rules.RESTART_PATIENCE)
    return DEFAULT_PATIENCE[bounded]


def _alpha(meth: Method, alpha: str | float | None) -> str | float:
    if alpha is None:
        return "a1"
    if not meth.uses_alpha:
        raise InvalidInputError(f"`alpha` applies to approx1/approx2 only, not {meth.name!r}")
    if isinstance(alpha, str):
        if alpha not in ALPHAS:
            raise InvalidInputError(f"unknown alpha {alpha!r}; known: {', '.join(ALPHAS)}")
        return alpha
    return _positive("alpha", alpha)


#: ``tol``'s default: ``|e| <= 1e-6`` in task units.
DEFAULT_TOL = 1e-6


def _tolerances(tol: Any, tol_pos: Any, tol_rot: Any) -> tuple[float, float | None, float | None]:
    """``(tol, tol_pos, tol_rot)`` validated: either the norm test (``tol``) or the parts test
    (``tol_pos``/``tol_rot``; a part not given is bounded by ``tol``'s default), not both."""
    parts = tol_pos is not None or tol_rot is not None
    if parts and tol is not None:
        raise InvalidInputError(
            "give `tol` (a bound on |e|) or `tol_pos`/`tol_rot` (bounds on the position and "
            "rotation parts of e), not both"
        )
    tol = DEFAULT_TOL if tol is None else _positive("tol", tol)
    pos = None if tol_pos is None else _positive("tol_pos", tol_pos)
    rot = None if tol_rot is None else _positive("tol_rot", tol_rot)
    return tol, pos, rot


def _damping(damping: float | str | None) -> float | str:
    if damping is None:
        return "adaptive"
    if isinstance(damping, str):
        if damping == "adaptive":
            return damping
        raise InvalidInputError(
            f"`damping` must be a positive number or 'adaptive', got {damping!r}"
        )
    return _positive("damping", damping)


@dataclass(frozen=True)
class SolveOptions:
    """Every setting of a solve, with the defaults resolved (build it with :meth:`create`).

    Attributes are :func:`jacobian_ik.solvers.solve`'s keyword arguments; see there. ``damping``
    is a number or ``"adaptive"``; ``patience`` is the first attempt's (restart attempts use
    :attr:`restart_patience`).
    """

    method: str
    alpha: str | float
    damping: float | str
    step: float | None
    step_space: str
    tol: float
    max_iter: int
    joint_limits: bool
    backtrack: bool
    patience: int
    fallback: str | None
    record: bool
    restarts: int
    seed: int | None
    engine: str
    tol_pos: float | None = None
    tol_rot: float | None = None

    @classmethod
    def create(
        cls,
        method: str | None = None,
        *,
        alpha: str | float | None = None,
        damping: float | str | None = None,
        step: float | None = None,
        step_space: str = "task",
        tol: float | None = None,
        max_iter: int | None = None,
        joint_limits: bool = True,
        backtrack: bool | None = None,
        patience: int | None = None,
        fallback: str | None = None,
        record: bool = False,
        restarts: int = 0,
        seed: int | None = None,
        engine: str = "auto",
        tol_pos: float | None = None,
        tol_rot: float | None = None,
    ) -> SolveOptions:
        """Validate ``solve``'s keyword arguments and resolve their defaults.

        Raises:
            InvalidInputError: naming the parameter that is wrong.
        """
        name = DEFAULT_METHOD if method is None else method
        meth = _method("method", name)
        alpha = _alpha(meth, alpha)
        damping = _damping(damping)
        if step is not None:
            step = _positive("step", step)
        check_step(step, step_space)
        if fallback is not None:
            _method("fallback", fallback)
        tol, tol_pos, tol_rot = _tolerances(tol, tol_pos, tol_rot)
        bounded = int(step is not None)
        max_iter = _count(
            "max_iter",
            DEFAULT_MAX_ITER[bounded] if max_iter is None else max_iter,
            0,
            MAX_ITER_LIMIT,
        )
        record = check_bool("record", record)
        if backtrack is not None:
            backtrack = check_bool("backtrack", backtrack)
        if not isinstance(engine, str) or engine not in ENGINES:
            raise InvalidInputError(f"unknown `engine` {engine!r}; known: {', '.join(ENGINES)}")
        restarts = _count("restarts", restarts, 0)
        if record and restarts:
            raise InvalidInputError("`record` keeps one trajectory per task; use restarts=0")
        return cls(
            method=name,
            alpha=alpha,
            damping=damping,
            step=None if step is None else float(step),
            step_space=step_space,
            tol=tol,
            max_iter=max_iter,
            joint_limits=check_bool("joint_limits", joint_limits),
            backtrack=not bounded if backtrack is None else bool(backtrack),
            patience=_patience(patience, bounded, restarts),
            fallback=fallback,
            record=bool(record),
            restarts=restarts,
            seed=_seed(seed),
            engine=engine,
            tol_pos=tol_pos,
            tol_rot=tol_rot,
        )

    @property
    def test(self) -> str:
        """The convergence test: ``"norm"`` (``|e| <= tol``) or ``"parts"`` (the position rows
        within ``tol_pos`` and the rotation rows within ``tol_rot``)."""
        return "norm" if self.tol_pos is None and self.tol_rot is None else "parts"

    def part_tolerances(self) -> tuple[float, float]:
        """``(tol_pos, tol_rot)`` of the parts test, a part not given bounded by ``tol``."""
        pos = self.tol if self.tol_pos is None else self.tol_pos
        rot = self.tol if self.tol_rot is None else self.tol_rot
        return pos, rot

    @property
    def meth(self) -> Method:
        """The method object."""
        return get_method(self.method)

    @property
    def fallback_meth(self) -> Method | None:
        """The fallback method object, or None."""
        return None if self.fallback is None else get_method(self.fallback)

    @property
    def adaptive(self) -> bool:
        """True for the error-scaled damping ``rules.DAMPING_SCALE * |e|^2``."""
        return isinstance(self.damping, str)

    @property
    def full(self) -> bool:
        """True for the full step (no step bound)."""
        return self.step is None

    def limit_rtol(self, last: bool = False) -> float:
        """The progress (a fraction of the error) that counts for ``patience`` while a limited
        joint sits at a bound after the update: ``rules.RESTART_LIMIT_RTOL`` in an attempt
        after which another start remains (with restarts: every attempt but the ``last``), else
        ``rules.STALL_RTOL``, as for any other iteration."""
        return rules.RESTART_LIMIT_RTOL if self.restarts and not last else rules.STALL_RTOL

    @property
    def restart_patience(self) -> int:
        """Patience of the restart attempts."""
        return min(self.patience, rules.RESTART_PATIENCE)

    def kernel_tuple(
        self, patience: int, joint_limits: bool, m: int, last: bool = False, rot_rows: int = 0
    ) -> tuple:
        """The compiled kernel's typed option tuple of an attempt (:func:`_kernel_tuple`,
        remembered: a single-task solve in a loop builds it once); ``last``: the last attempt
        (:meth:`limit_rtol`); ``rot_rows``: the task's trailing rotation rows (the parts
        test)."""
        return _kernel_tuple(
            self, int(patience), bool(joint_limits), int(m), bool(last), int(rot_rows)
        )


@lru_cache(maxsize=256)
def _kernel_tuple(
    opts: SolveOptions, patience: int, joint_limits: bool, m: int, last: bool, rot_rows: int
) -> tuple:
    """The compiled kernel's typed option tuple (see :data:`jacobian_ik.solvers.fast.OPTIONS`).

    ``damping`` is the fixed lambda, or the scale of ``|e|^2`` when ``adaptive``.
    ``(tol, max_iter, patience, adaptive, damping, code, joint_limits, backtrack, alpha value,
    alpha by_trace, step, joint step, *rules.KERNEL_RULES, SINGULAR_RTOL, TINY_TRACE,
    limit_rtol, tol_pos, tol_rot, rot_rows)`` (``tol_pos`` -1: the norm test):
    ``code`` is the method's index in :data:`.kernel_methods.METHOD_CODES`, alpha is
    :func:`.kernel_methods.alpha_spec` (for a method without alpha: a1's, unused), ``step`` is -1
    for the full step; ``m`` is the task dimension (alpha a2 is 2m / tr M).
    """
    value, by_trace = alpha_spec(opts.alpha if opts.meth.uses_alpha else "a1", m)
    return (
        opts.tol,
        opts.max_iter,
        patience,
        opts.adaptive,
        rules.DAMPING_SCALE if opts.adaptive else float(opts.damping),
        METHOD_CODES.index(opts.method),
        joint_limits,
        opts.backtrack,
        value,
        by_trace,
        -1.0 if opts.step is None else float(opts.step),
        opts.step_space == "joint",
        *rules.KERNEL_RULES,
        float(SINGULAR_RTOL),
        float(TINY_TRACE),
        opts.limit_rtol(last),
        -1.0 if opts.test == "norm" else opts.part_tolerances()[0],
        -1.0 if opts.test == "norm" else opts.part_tolerances()[1],
        rot_rows,
    )
