"""A solver: settings validated once (:class:`Solver`), run by :meth:`Solver.solve`.

``Solver(method, step=..., tolerance=..., restarts=..., limits=..., ...)`` holds one solve's
settings, each a small frozen object that validated itself when made: the method with its
parameters (:mod:`.methods`: ``Levenberg(damping=0.01)``, ``FirstApprox(alpha="a2")``), the step
rule (:class:`.step.Step`), the convergence test (:class:`.tolerance.Tolerance`), the restart
policy (:class:`.restarts.Restarts`) and the joint limits (:class:`.limits.Limits`); the solver
resolves the defaults that depend on them (``max_iter``, ``patience``, ``backtrack``). Its
:meth:`~Solver.solve` iterates ``q <- q + xi J^T B e`` until ``|e| <= tol`` in the engine
:func:`.kernel.choose_engine` picks: the compiled kernel (:mod:`.kernel`, which reads
:meth:`Solver.kernel_options`) or the numpy reference loop (:mod:`.loop`).
"""

from __future__ import annotations

import dataclasses
import time
import weakref
from dataclasses import dataclass, field
from functools import lru_cache, partial
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from ..models import InvalidInputError, Robot
from ..models.checks import check_bool, check_int, real_array, real_values
from . import kernel, rules
from .limits import Limits
from .loop import Attempt, iterate, rotation_rows
from .methods import SINGULAR_RTOL, TINY_TRACE, Method, get_method
from .restarts import AttemptFn, Restarts, rounds, start_key, with_restarts
from .rules import STATUSES
from .step import Step
from .tolerance import Tolerance

__all__ = [
    "DEFAULT_MAX_ITER",
    "DEFAULT_METHOD",
    "DEFAULT_PATIENCE",
    "ENGINES",
    "MAX_ITER_LIMIT",
    "NEEDS_FULL_RANK",
    "SolveResult",
    "Solver",
    "as_method",
    "pose_goals",
]

#: The method a solver uses when none is given.
DEFAULT_METHOD = "levenberg"

#: Implementations of the iteration: ``auto`` picks the compiled one where it applies.
ENGINES = ("auto", "numpy", "numba")

#: Defaults that depend on the step rule: (full step, bounded step).
DEFAULT_MAX_ITER = (500, 200_000)
DEFAULT_PATIENCE = (30, 20_000)

#: The largest ``max_iter`` accepted (a bounded step of 0.0005 crosses 50 km in it).
MAX_ITER_LIMIT = 100_000_000

_NAMES = np.array(STATUSES)


@dataclass(frozen=True)
class SolveResult:
    """Outcome of :meth:`Solver.solve` (and :func:`jacobian_ik.solvers.solve`); array fields
    have the tasks' leading shape ``(...)``.

    Attributes:
        q: Final configurations ``(..., n)``.
        iterations: Updates applied to each task ``(...)``.
        status: One of :data:`STATUSES` per task ``(...)``.
        error: Final distance ``|x_f - k(q)|`` ``(...)`` [task units].
        seconds: Wall time of the whole call [s].
        fallbacks: Steps taken by the ``fallback`` method per task ``(...)``.
        trajectory: With ``record=True``, configurations ``(..., T + 1, n)``; a task that
            finished early repeats its final configuration.
        task_trajectory: With ``record=True``, task positions ``(..., T + 1, m)``.
        test: The convergence test the ``converged`` tasks passed: ``"norm"`` (``|e| <= tol``)
            or ``"parts"`` (position rows within ``tol_pos``, rotation rows within
            ``tol_rot``).
        position_error: For a pose task or the parts test, the norm of the position rows of
            each task's final error ``(...)`` [m], else None.
        rotation_error: Likewise the norm of its rotation rows ``(...)`` [rad] (the angle of
            the remaining rotation, for a pose).
    """

    q: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    error: np.ndarray
    seconds: float
    fallbacks: np.ndarray | None = None
    trajectory: np.ndarray | None = field(default=None, repr=False)
    task_trajectory: np.ndarray | None = field(default=None, repr=False)
    test: str = "norm"
    position_error: np.ndarray | None = field(default=None, repr=False)
    rotation_error: np.ndarray | None = field(default=None, repr=False)

    @property
    def converged(self) -> np.ndarray:
        """True where the status is ``converged``."""
        return np.asarray(self.status == "converged")

    @property
    def success_rate(self) -> float:
        """Fraction of tasks that converged."""
        return float(np.mean(self.converged))


def as_method(name: str, value: Any) -> Method:
    """``value`` if it is a method object, else the default instance of the method named
    ``value``; the error names the parameter ``name``."""
    if isinstance(value, Method):
        return value
    try:
        return get_method(value)
    except InvalidInputError as exc:
        raise InvalidInputError(f"`{name}`: {exc}") from None


def _setting(name: str, value: Any, kind: type) -> Any:
    """``value`` if it is a ``kind`` (None: the shared ``kind()``); a plain value ``solve``
    takes for it (``step=0.05``, ``tolerance=1e-6``, ``restarts=5``, ``limits=False``) is
    wrapped as ``kind(value)``; anything else is an InvalidInputError."""
    if value is None:
        return _DEFAULTS[kind]
    if isinstance(value, kind):
        return value
    plain = (bool,) if kind is Limits else (int, float, np.integer, np.floating)
    if isinstance(value, plain) and (kind is Limits or not isinstance(value, bool)):
        return kind(value)
    what = "True or False" if kind is Limits else "a number"
    raise InvalidInputError(f"`{name}` must be a {kind.__name__} or {what}, got {value!r}")


#: The settings a :class:`Solver` holds, in its repr's order.
_FIELDS = (
    "method",
    "step",
    "tolerance",
    "restarts",
    "limits",
    "max_iter",
    "patience",
    "backtrack",
    "fallback",
    "record",
    "engine",
)


def _patience(patience: Any, bounded: int, restarts: int) -> int:
    """The first attempt's patience: as given, else the step rule's default (with restarts at
    most ``rules.RESTART_PATIENCE``: a start that stops progressing is cheaper to replace)."""
    if patience is not None:
        return check_int("patience", patience, 1)
    if restarts:
        return min(DEFAULT_PATIENCE[bounded], rules.RESTART_PATIENCE)
    return DEFAULT_PATIENCE[bounded]


class Solver:
    """One solve's settings, validated when made; :meth:`solve` runs them.

    Args:
        method: A :class:`~.methods.Method` carrying its parameters (``Levenberg(damping=0.01)``,
            ``FirstApprox(alpha="a2")``), or a name of :data:`~jacobian_ik.solvers.METHODS`
            (its default instance); None: ``levenberg`` with the error-scaled damping.
        step: The step rule (:class:`~.step.Step`, or a number: ``Step(number)``; default the
            full step).
        tolerance: The convergence test (:class:`~.tolerance.Tolerance`, or a number: the
            norm test; default ``|e| <= 1e-6``).
        restarts: The restart policy (:class:`~.restarts.Restarts`, or a count: unseeded
            restarts; default none).
        limits: The joint limits (:class:`~.limits.Limits`, or True/False; default
            enforced).
        max_iter: Iteration cap (default 500 for full steps, 200 000 for bounded steps).
        patience: Iterations without 1 % progress before a task is ``stalled`` or ``limit``
            (default 30 for full steps, 20 000 for bounded steps; with restarts at most
            ``rules.RESTART_PATIENCE``).
        backtrack: Halve ``xi`` while the actual error grows (default: on for full steps, off
            for bounded steps).
        fallback: A method (or its name) used for one step wherever ``method``'s step would not
            shorten the distance, or None.
        record: Keep the trajectories (not with restarts).
        engine: ``"auto"``, ``"numpy"`` or ``"numba"`` (:func:`.kernel.choose_engine`).

    The attributes hold the settings with every default resolved (``Solver().max_iter ==
    500``). A solver is frozen and compares and hashes by those values. To change a setting,
    use :meth:`replace`, which resolves the defaults again from what was given (a full step's
    ``max_iter``, ``patience`` and ``backtrack`` differ from a bounded step's);
    ``dataclasses.replace`` refuses a solver, since it would carry over resolved defaults.

    Raises:
        InvalidInputError: naming the parameter that is wrong.
    """

    __slots__ = (*_FIELDS, "_given")

    method: Method
    step: Step
    tolerance: Tolerance
    restarts: Restarts
    limits: Limits
    max_iter: int
    patience: int
    backtrack: bool
    fallback: Method | None
    record: bool
    engine: str
    _given: dict[str, Any]  # the arguments it was made with (:meth:`replace`, pickling)

    def __init__(
        self,
        method: Method | str | None = None,
        *,
        step: Step | float | None = None,
        tolerance: Tolerance | float | None = None,
        restarts: Restarts | int | None = None,
        limits: Limits | bool | None = None,
        max_iter: int | None = None,
        patience: int | None = None,
        backtrack: bool | None = None,
        fallback: Method | str | None = None,
        record: bool = False,
        engine: str = "auto",
    ) -> None:
        max_iter_given = max_iter
        step = cast(Step, _setting("step", step, Step))
        bounded = int(not step.full)
        if max_iter is None:
            max_iter = DEFAULT_MAX_ITER[bounded]
        if not isinstance(engine, str) or engine not in ENGINES:
            raise InvalidInputError(f"unknown `engine` {engine!r}; known: {', '.join(ENGINES)}")
        values = dict(
            method=as_method("method", DEFAULT_METHOD if method is None else method),
            step=step,
            fallback=None if fallback is None else as_method("fallback", fallback),
            tolerance=_setting("tolerance", tolerance, Tolerance),
            max_iter=check_int("max_iter", max_iter, 0, MAX_ITER_LIMIT),
            record=check_bool("record", record),
            backtrack=not bounded if backtrack is None else check_bool("backtrack", backtrack),
            engine=engine,
            restarts=_setting("restarts", restarts, Restarts),
            limits=_setting("limits", limits, Limits),
        )
        if values["record"] and values["restarts"].count:
            raise InvalidInputError("`record` keeps one trajectory per task; use restarts=0")
        values["patience"] = _patience(patience, bounded, values["restarts"].count)
        for name in _FIELDS:  # (frozen: set once, here)
            object.__setattr__(self, name, values[name])
        given: dict[str, Any] = dict(method=method, step=step, tolerance=tolerance)
        given.update(restarts=restarts)
        given.update(limits=limits, max_iter=max_iter_given, patience=patience)
        given.update(backtrack=backtrack, fallback=fallback, record=record, engine=engine)
        object.__setattr__(self, "_given", given)

    def replace(self, **changes: Any) -> Solver:
        """A solver with ``changes`` to the arguments this one was made with; the defaults
        not given are resolved again (``Solver().replace(step=Step(0.05)).max_iter ==
        200_000``, as for ``Solver(step=Step(0.05))``)."""
        unknown = sorted(set(changes) - set(self._given))
        if unknown:
            raise InvalidInputError(f"unknown Solver setting(s): {', '.join(unknown)}")
        return Solver(**{**self._given, **changes})

    def _values(self) -> tuple[Any, ...]:
        return tuple(getattr(self, name) for name in _FIELDS)

    def __setattr__(self, name: str, value: Any) -> None:
        raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r} of a Solver")

    def __delattr__(self, name: str) -> None:
        raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r} of a Solver")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Solver):
            return NotImplemented
        return self._values() == other._values()

    def __hash__(self) -> int:
        return hash(self._values())

    def __repr__(self) -> str:
        inner = ", ".join(f"{name}={getattr(self, name)!r}" for name in _FIELDS)
        return f"Solver({inner})"

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickled (and copied) as the arguments it was made with."""
        return (_from_given, (self._given,))

    @property
    def restart_patience(self) -> int:
        """Patience of the restart attempts."""
        return min(self.patience, rules.RESTART_PATIENCE)

    def limit_rtol(self, last: bool = False) -> float:
        """The progress (a fraction of the error) that counts for ``patience`` while a limited
        joint sits at a bound after the update: ``rules.RESTART_LIMIT_RTOL`` in an attempt
        after which another start remains (with restarts: every attempt but the ``last``), else
        ``rules.STALL_RTOL``, as for any other iteration."""
        if self.restarts.count and not last:
            return rules.RESTART_LIMIT_RTOL
        return rules.STALL_RTOL

    def kernel_options(
        self, patience: int, joint_limits: bool, m: int, last: bool = False, rot_rows: int = 0
    ) -> kernel.KernelOptions:
        """The kernel's options of an attempt (made once per equal solver and attempt: a
        single-task solve in a loop builds them once): each settings object writes its own
        fields; ``patience`` is the attempt's, ``joint_limits`` whether they apply, ``m`` the
        task rows (alpha a2 is 2m / tr M), ``last`` the last attempt
        (:meth:`limit_rtol`), ``rot_rows`` the task's trailing rotation rows (the parts test)."""
        return _kernel_options(self, int(patience), bool(joint_limits), int(m), last, rot_rows)

    def solve(self, robot: Robot, q0: ArrayLike, goal: ArrayLike) -> SolveResult:
        """Solve ``k(q) = goal`` from ``q0`` (:func:`jacobian_ik.solvers.solve` with these
        settings; see there for the arguments, the result and the errors)."""
        t_start = time.perf_counter()
        _check_rank(robot, self.method.name)
        _check_parts(robot, self.tolerance)
        q, xf, lead = _tasks(robot, q0, pose_goals(robot, goal))
        engine = kernel.choose_engine(self, robot, q.shape[0])
        limits = self.limits.apply(robot)
        q = _check_start(robot, q, limits)
        if engine.name == "numba" and self.restarts.count:  # every attempt in one parallel loop
            best = _kernel_with_restarts(robot, self, limits, q, xf)
        elif engine.name == "numba":
            best = _kernel_solve(robot, self, limits, q, xf)
        else:
            attempt = _numpy_attempt(robot, self, limits)
            run = partial(rounds, attempt, robot)
            first = attempt(q, xf, self.patience, self.limit_rtol())
            best = with_restarts(run, robot, self, xf, first)
        return _result(robot, best, lead, time.perf_counter() - t_start, self, xf)


def _from_given(given: dict[str, Any]) -> Solver:
    """The :class:`Solver` made with the arguments ``given`` (its pickle)."""
    return Solver(**given)


#: The settings a solver uses when one is not given (frozen: shared).
_DEFAULTS: dict[type, Any] = {kind: kind() for kind in (Step, Tolerance, Restarts, Limits)}


@lru_cache(maxsize=256)
def _kernel_options(
    solver: Solver, patience: int, joint_limits: bool, m: int, last: bool, rot_rows: int
) -> kernel.KernelOptions:
    """:meth:`Solver.kernel_options`, remembered by the solver's value (its settings are
    validated and normalised, so equal solvers run alike)."""
    return kernel.KernelOptions(
        **solver.method.kernel_fields(m),
        **solver.step.kernel_fields(),
        **solver.tolerance.kernel_fields(),
        **rules.KERNEL_RULES,
        singular_rtol=float(SINGULAR_RTOL),
        tiny_trace=float(TINY_TRACE),
        max_iter=solver.max_iter,
        patience=patience,
        joint_limits=joint_limits,
        backtrack=solver.backtrack,
        limit_rtol=solver.limit_rtol(bool(last)),
        rot_rows=int(rot_rows),
    )


def _check_parts(robot: Robot, opts: Tolerance) -> None:
    """``tol_rot`` needs rotation rows and ``tol_pos`` position rows in the robot's task."""
    rot = rotation_rows(robot)
    if opts.tol_rot is not None and rot == 0:
        raise InvalidInputError(
            f"`tol_rot`: the task of {robot.name!r} ({', '.join(robot.task_names)}) has no "
            "rotation rows; use tol_pos (or tol)"
        )
    if opts.tol_pos is not None and rot == robot.m:
        raise InvalidInputError(f"`tol_pos`: the task of {robot.name!r} has no position rows")


def pose_goals(robot: Robot, goal: ArrayLike) -> ArrayLike:
    """``goal`` as the robot's goal vectors: homogeneous transforms ``(..., 4, 4)`` of a pose
    task become position and unit quaternion (w, x, y, z) ``(..., 7)``; anything else is
    returned as given (:meth:`Robot.check_x` checks it).

    Raises:
        InvalidInputError: a transform that is not finite, whose last row is not ``0 0 0 1``
            or whose rotation is not orthonormal with determinant 1 (within 1e-6).
    """
    if not robot.pose:
        return goal
    arr = np.asarray(goal)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        return goal
    mat = real_array(real_values(arr, "goal"), "goal")
    bottom = mat[..., 3, :]
    rot = mat[..., :3, :3]
    gram = np.swapaxes(rot, -1, -2) @ rot
    if (
        np.abs(bottom - [0.0, 0.0, 0.0, 1.0]).max(initial=0.0) > 1e-12
        or np.abs(gram - np.eye(3)).max(initial=0.0) > 1e-6
        or np.abs(np.linalg.det(rot) - 1.0).max(initial=0.0) > 1e-6
    ):
        raise InvalidInputError(
            "`goal` of shape (..., 4, 4) must be homogeneous transforms: last row 0 0 0 1 and "
            "an orthonormal rotation with determinant 1 (within 1e-6)"
        )
    from ..models.chain import mat2quat  # (here: importing solvers does not import mujoco)

    return np.concatenate([mat[..., :3, 3], mat2quat(rot)], axis=-1)


#: Methods whose ``B`` needs ``M = J J^T`` of full rank m: ``pinv`` (``M^-1``) and ``adjoint``
#: (``adj(M)``, whose range is M's null space, which ``J^T`` maps to zero, when M has rank
#: m - 1). With fewer joints than task rows they never take a step.
NEEDS_FULL_RANK = ("pinv", "adjoint")


def _check_rank(robot: Robot, method: str) -> None:
    """InvalidInputError for a method of :data:`NEEDS_FULL_RANK` when ``n < m``."""
    if method in NEEDS_FULL_RANK and robot.n < robot.m:
        raise InvalidInputError(
            f"`method` {method!r} needs M = J J^T invertible, but {robot.name!r} has "
            f"{robot.n} joints for {robot.m} task rows (M has rank <= {robot.n} < {robot.m} "
            "everywhere, so every task would end 'singular' or 'stalled' without moving); use "
            "levenberg, lm, mlm, transpose, approx1 or approx2"
        )


def _tasks(
    robot: Robot, q0: ArrayLike, goal: ArrayLike
) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Validated ``q (N, n)`` (a copy), goals ``(N, m)`` and the tasks' leading shape."""
    q0 = cast(np.ndarray, robot.check_q(q0, "q0"))
    goal = cast(np.ndarray, robot.check_x(goal, "goal"))
    lead = q0.shape[:-1]
    if goal.shape[:-1] == lead:  # the common case, without broadcasting overhead
        return q0.reshape(-1, robot.n).copy(), goal.reshape(-1, robot.goal_dim), lead
    try:
        lead = np.broadcast_shapes(q0.shape[:-1], goal.shape[:-1])
    except ValueError:
        raise InvalidInputError(
            f"`q0` {q0.shape} and `goal` {goal.shape}: their leading (task) shapes "
            f"{q0.shape[:-1]} and {goal.shape[:-1]} do not broadcast"
        ) from None
    q = np.broadcast_to(q0, (*lead, robot.n)).reshape(-1, robot.n).copy()
    return q, np.broadcast_to(goal, (*lead, robot.goal_dim)).reshape(-1, robot.goal_dim), lead


def _check_start(robot: Robot, q: np.ndarray, joint_limits: bool) -> np.ndarray:
    """With joint limits, ``q`` must lie within them; a start within the ``rules.LOCK_ATOL``
    slack outside a limit is moved onto it. Returns the start."""
    if not joint_limits or not ((q < robot.lower).any() or (q > robot.upper).any()):
        return q
    lo, hi = _limit_bounds(robot)
    if (q < lo).any() or (q > hi).any():
        lower, upper = np.round(robot.lower, 4).tolist(), np.round(robot.upper, 4).tolist()
        raise InvalidInputError(
            f"`q0` must lie within the joint limits of {robot.name!r} (lower {lower}, "
            f"upper {upper})"
        )
    return robot.clip(q)


#: :func:`_limit_bounds` by robot (a robot's limits never change once loaded).
_LIMIT_BOUNDS: weakref.WeakKeyDictionary[Robot, tuple[np.ndarray, np.ndarray]] = (
    weakref.WeakKeyDictionary()
)


def _limit_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The joint limits with ``rules.LOCK_ATOL`` slack, +-inf for unlimited joints (cached)."""
    cached = _LIMIT_BOUNDS.get(robot)
    if cached is None:
        lo = np.where(robot.limited, robot.lower - rules.LOCK_ATOL, -np.inf)
        hi = np.where(robot.limited, robot.upper + rules.LOCK_ATOL, np.inf)
        cached = _LIMIT_BOUNDS[robot] = (lo, hi)
    return cached


def _numpy_attempt(robot: Robot, opts: Solver, joint_limits: bool) -> AttemptFn:
    """One attempt of the numpy reference loop (:func:`.loop.iterate`)."""

    def attempt(q: np.ndarray, goals: np.ndarray, patience: int, limit_rtol: float) -> Attempt:
        return iterate(robot, opts, q, goals, patience, joint_limits, limit_rtol)

    return attempt


def _kernel_solve(
    robot: Robot, opts: Solver, joint_limits: bool, q: np.ndarray, goals: np.ndarray
) -> Attempt:
    """One attempt (no restarts) in the compiled kernel (:func:`.kernel.solve_kernel`)."""
    options = opts.kernel_options(
        opts.patience, joint_limits, robot.m, rot_rows=rotation_rows(robot)
    )
    q, iterations, codes, error, paths = kernel.solve_kernel(robot, q, goals, options, opts.record)
    traj = (None, None) if paths is None else (list(paths[0]), list(paths[1]))
    return Attempt(q, iterations, codes, error, np.zeros(q.shape[0], dtype=int), *traj)


def _kernel_with_restarts(
    robot: Robot, opts: Solver, joint_limits: bool, q: np.ndarray, goals: np.ndarray
) -> Attempt:
    """The first attempt and the restarts (:func:`.restarts.with_restarts`' rule) run inside
    the compiled kernel (:func:`.kernel.restarts_kernel`)."""
    rot = rotation_rows(robot)
    first = opts.kernel_options(opts.patience, joint_limits, robot.m, rot_rows=rot)
    again = opts.kernel_options(opts.restart_patience, joint_limits, robot.m, rot_rows=rot)
    last = opts.kernel_options(opts.restart_patience, joint_limits, robot.m, True, rot)
    # (with max_iter = 0 no attempt can iterate: none is made)
    tries = opts.restarts.count if opts.max_iter > 0 else 0
    q, iterations, codes, error = kernel.restarts_kernel(
        robot, q, goals, (first, again, last), tries, start_key(opts.restarts.seed)
    )
    return Attempt(q, iterations, codes, error, np.zeros(q.shape[0], dtype=int))


def _result(
    robot: Robot,
    best: Attempt,
    lead: tuple[int, ...],
    seconds: float,
    opts: Solver,
    xf: np.ndarray,
) -> SolveResult:
    """The :class:`SolveResult` with the tasks' leading shape ``lead``."""
    parts = None
    if opts.tolerance.test == "parts" or robot.pose:
        e = robot.task_error(robot.fk(best.q), xf)
        k = robot.m - rotation_rows(robot)
        parts = (np.linalg.norm(e[..., :k], axis=-1), np.linalg.norm(e[..., k:], axis=-1))
    trajectory = task_trajectory = None
    if best.trajectory is not None and best.task_trajectory is not None:
        traj_q, traj_x = np.stack(best.trajectory), np.stack(best.task_trajectory)
        steps = traj_q.shape[0]  # T + 1 (explicit: an empty batch has no -1 to infer)
        trajectory = np.moveaxis(traj_q, 0, -2).reshape(*lead, steps, robot.n)
        task_trajectory = np.moveaxis(traj_x, 0, -2).reshape(*lead, steps, robot.goal_dim)
    return SolveResult(
        q=best.q.reshape(*lead, robot.n),
        iterations=best.iterations.reshape(lead),
        status=_NAMES[best.status].reshape(lead),
        error=best.error.reshape(lead),
        seconds=seconds,
        fallbacks=best.fallbacks.reshape(lead),
        trajectory=trajectory,
        task_trajectory=task_trajectory,
        test=opts.tolerance.test,
        position_error=None if parts is None else parts[0].reshape(lead),
        rotation_error=None if parts is None else parts[1].reshape(lead),
    )
