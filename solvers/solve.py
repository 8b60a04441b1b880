"""The iterative IK solver: ``q <- q + xi J^T B e`` until ``|e| <= tol``."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache, partial
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from ..models import InvalidInputError, Robot
from ..models.checks import real_array, real_values
from . import fast, rules
from .loop import Attempt, iterate, rotation_rows
from .options import DEFAULT_METHOD, ENGINES, SolveOptions
from .restarts import AttemptFn, rounds, start_key, with_restarts
from .rules import RESTART_PATIENCE, STALL_RTOL, STATUSES

__all__ = [
    "DEFAULT_METHOD",
    "ENGINES",
    "RESTART_PATIENCE",
    "STALL_RTOL",
    "STATUSES",
    "SolveOptions",
    "SolveResult",
    "pose_goals",
    "solve",
]

_NAMES = np.array(STATUSES)


@dataclass(frozen=True)
class SolveResult:
    """Outcome of :func:`solve`; array fields have the tasks' leading shape ``(...)``.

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


def solve(
    robot: Robot,
    q0: ArrayLike,
    goal: ArrayLike,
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
) -> SolveResult:
    """Solve ``k(q) = goal`` from ``q0`` with one of the paper's methods.

    Each iteration computes ``e = goal - k(q)``, ``M = J J^T``, the method's ``B`` and
    ``dq = xi J^T B e`` with ``xi`` from the step rule (:mod:`jacobian_ik.solvers.step`).
    Many tasks are solved at once: ``q0`` of shape ``(N, n)`` and ``goal`` of shape ``(N, m)``
    (any broadcastable leading axes) run in lockstep, each task frozen once it has finished.

    With nothing but ``tol`` given, the robust practical default is used: damped least
    squares (``levenberg``) with error-scaled damping ``lambda = 0.1 |e|^2``
    (:data:`~.rules.DAMPING_SCALE`; Sugihara's ``E = e^T e / 2`` scaled down, chosen on
    validation tasks: large far from the goal, vanishing near it, so the last steps are
    Gauss-Newton steps), the full step, and backtracking (``xi`` halved up to 10 times while
    the actual error grows).
    The paper's experiments (``jacobian-ik reproduce``) instead pass their settings explicitly:
    a method, ``step=0.0005`` and no backtracking.

    Joint limits: after every update the limited joints are clipped into their range
    (projection onto the box); unlimited revolute joints are left unwrapped.

    Args:
        robot: A robot from :func:`jacobian_ik.models.load`.
        q0: Initial configurations ``(..., n)`` [rad, m]; must lie within the joint limits
            when ``joint_limits``.
        goal: Goal task positions ``(..., m)``; for a pose task, position and unit quaternion
            (w, x, y, z) ``(..., 7)``, or homogeneous transforms ``(..., 4, 4)`` (rotation
            orthonormal within 1e-6, last row ``0 0 0 1``).
        method: A method name of :data:`jacobian_ik.solvers.METHODS`; None for the default.
        alpha: For ``approx1``/``approx2``: ``"a1"``..``"a5"`` or a positive number (default
            ``"a1"``, the pessimistic value that always preserves convergence).
        damping: lambda of ``levenberg``/``lm``: a positive number or ``"adaptive"``
            (``rules.DAMPING_SCALE * |e|^2`` = ``0.1 |e|^2``, the default).
        step: Bound on each step (None: the full step).
        step_space: ``"task"`` (bound the predicted task motion ``|J dq|``) or ``"joint"``
            (bound ``|dq|``).
        tol: Stop when ``|e| <= tol`` (Euclidean norm over all task coordinates; default
            1e-6, the norm test).
        tol_pos: With ``tol_rot``, the parts test instead of the norm: stop when the position
            rows of e are within ``tol_pos`` [m] (Euclidean norm) and the rotation rows (a
            pose's rotation vector, or a planar angle) within ``tol_rot`` [rad]; a part not
            given is bounded by 1e-6. Not together with ``tol``. ``SolveResult.test`` says
            which test the tasks passed.
        tol_rot: The rotation rows' bound of the parts test [rad].
        max_iter: Iteration cap (default 500 for full steps, 200 000 for bounded steps).
        joint_limits: Clip the limited joints into range after each step.
        backtrack: Halve ``xi`` while the actual error grows (default: on for full steps,
            off for bounded steps).
        patience: A task whose error has not fallen below ``1 - STALL_RTOL`` (99 %) of its
            value at the last such improvement for this many iterations is
            ``stalled`` (or ``limit`` when a joint sits at a limit). Default 30 for full steps,
            20 000 for bounded steps.
        fallback: A method (e.g. ``"transpose"``) used for one step wherever ``method``'s
            step would not shorten the distance (``<e, M B e> <= 0``, or a step too small to
            change q in floating point), as the paper advises for mLM. Without it such a task
            ends ``stalled``.
        record: Keep the trajectories.
        restarts: Re-solve each task that did not converge from up to this many random
            configurations within the limits (drawn from ``seed``). Off by default: a local
            method that ends at a joint limit usually needs another arm branch, and only a new
            start finds it. ``iterations`` then counts all attempts. With restarts every attempt
            (the first one too, unless ``patience`` is given) gives up after
            ``rules.RESTART_PATIENCE`` (3) iterations without 1 % progress, and without
            ``rules.RESTART_LIMIT_RTOL`` (30 %) progress while a joint sits at a limit (except
            the last attempt, after which no start remains): a start that stops progressing, or
            creeps along a limit, is cheaper to replace than to wait on.
        seed: Seed of the restart configurations (task ``t`` of the batch gets the same starts
            for the same seed, whatever the other tasks do; None: fresh ones every call).
        engine: ``"auto"`` (the compiled kernel of :mod:`jacobian_ik.solvers.fast` where it
            applies: numba installed, compiled kinematics for the robot, any method but
            ``adjoint``, alpha other than ``"a5"``, no fallback, a recording of at most
            ``fast.RECORD_MAX_BYTES``; numpy otherwise), ``"numpy"`` (the reference
            implementation) or ``"numba"`` (raise, naming the options the kernel does not
            support, where it does not apply).

    All arguments are validated once into a :class:`SolveOptions` (:meth:`SolveOptions.create`).

    Returns:
        A :class:`SolveResult`. An unreachable goal ends as ``stalled``, ``limit`` or
        ``max_iter``, never ``converged``; nothing returned is NaN or inf.

    Raises:
        InvalidInputError: an invalid argument, or a method of :data:`NEEDS_FULL_RANK` on a
            robot with fewer joints than task rows (``n < m``, e.g. a 5-joint arm's pose): its
            ``M = J J^T`` is singular at every configuration, so it could not take one step.
    """
    t_start = time.perf_counter()
    opts = _options(
        method,
        alpha=alpha,
        damping=damping,
        step=step,
        step_space=step_space,
        tol=tol,
        max_iter=max_iter,
        joint_limits=joint_limits,
        backtrack=backtrack,
        patience=patience,
        fallback=fallback,
        record=record,
        restarts=restarts,
        seed=seed,
        engine=engine,
        tol_pos=tol_pos,
        tol_rot=tol_rot,
    )
    _check_rank(robot, opts.method)
    _check_parts(robot, opts)
    q, xf, lead = _tasks(robot, q0, pose_goals(robot, goal))
    compiled = _use_kernel(robot, opts, q.shape[0])
    limits = opts.joint_limits and bool(robot.limited.any())
    q = _check_start(robot, q, limits)
    if compiled and opts.restarts:  # every attempt of a task in one parallel loop
        best = _kernel_with_restarts(robot, opts, limits, q, xf)
    elif compiled:
        best = _kernel_solve(robot, opts, limits, q, xf)
    else:
        attempt = _numpy_attempt(robot, opts, limits)
        run = partial(rounds, attempt, robot)
        first = attempt(q, xf, opts.patience, opts.limit_rtol())
        best = with_restarts(run, robot, opts, xf, first)
    return _result(robot, best, lead, time.perf_counter() - t_start, opts, xf)


def _check_parts(robot: Robot, opts: SolveOptions) -> None:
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


def _use_kernel(robot: Robot, opts: SolveOptions, n_tasks: int) -> bool:
    """True where the compiled kernel runs; raises for ``engine="numba"`` where it cannot."""
    if opts.engine == "numpy":
        return False
    blockers = fast.unsupported(opts, n_tasks, robot.n + robot.m)
    if not fast.AVAILABLE:
        blockers.append("no numba (not installed, or JACOBIAN_IK_DISABLE_NUMBA set)")
    elif fast.kernel_spec(robot) is None:
        blockers.append(f"robot {robot.name!r} with the {robot.backend!r} backend")
    if opts.engine == "numba" and blockers:
        raise InvalidInputError(
            f"engine='numba' cannot run: {'; '.join(blockers)} (the kernel runs "
            f"{'/'.join(fast.KERNEL_METHODS)} with compiled kinematics, alpha a1-a4 or a "
            "number, no fallback, and records up to fast.RECORD_MAX_BYTES; engine='auto' "
            "falls back to numpy)"
        )
    return not blockers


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


def _options(method: str | None, **kwargs: Any) -> SolveOptions:
    """:meth:`SolveOptions.create`, remembered for repeated calls with the same arguments (a
    single-task solve in a loop validates its options once)."""
    values = tuple(kwargs.values())
    try:
        # the types are part of the key: 1, 1.0 and True are equal but not equally valid
        return _cached_options(method, tuple(kwargs), values, tuple(map(type, values)))
    except TypeError:  # an unhashable argument: validate it (and say what is wrong) uncached
        return SolveOptions.create(method, **kwargs)


@lru_cache(maxsize=256)
def _cached_options(
    method: str | None, names: tuple[str, ...], values: tuple[Any, ...], types: tuple[type, ...]
) -> SolveOptions:
    return SolveOptions.create(method, **dict(zip(names, values)))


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


def _limit_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The joint limits with ``rules.LOCK_ATOL`` slack, +-inf for unlimited joints (cached)."""
    cached = robot.__dict__.get("_limit_bounds")
    if cached is None:
        lo = np.where(robot.limited, robot.lower - rules.LOCK_ATOL, -np.inf)
        hi = np.where(robot.limited, robot.upper + rules.LOCK_ATOL, np.inf)
        cached = robot.__dict__["_limit_bounds"] = (lo, hi)
    return cached


def _numpy_attempt(robot: Robot, opts: SolveOptions, joint_limits: bool) -> AttemptFn:
    """One attempt of the numpy reference loop (:func:`.loop.iterate`)."""

    def attempt(q: np.ndarray, goals: np.ndarray, patience: int, limit_rtol: float) -> Attempt:
        return iterate(robot, opts, q, goals, patience, joint_limits, limit_rtol)

    return attempt


def _kernel_solve(
    robot: Robot, opts: SolveOptions, joint_limits: bool, q: np.ndarray, goals: np.ndarray
) -> Attempt:
    """One attempt (no restarts) in the compiled kernel (:func:`.fast.solve_kernel`)."""
    options = opts.kernel_tuple(opts.patience, joint_limits, robot.m, rot_rows=rotation_rows(robot))
    q, iterations, codes, error, paths = fast.solve_kernel(robot, q, goals, options, opts.record)
    traj = (None, None) if paths is None else (list(paths[0]), list(paths[1]))
    return Attempt(q, iterations, codes, error, np.zeros(q.shape[0], dtype=int), *traj)


def _kernel_with_restarts(
    robot: Robot, opts: SolveOptions, joint_limits: bool, q: np.ndarray, goals: np.ndarray
) -> Attempt:
    """The first attempt and the restarts (:func:`.restarts.with_restarts`' rule) run inside
    the compiled kernel (:func:`.fast.restarts_kernel`)."""
    first = opts.kernel_tuple(opts.patience, joint_limits, robot.m, rot_rows=rotation_rows(robot))
    again = opts.kernel_tuple(
        opts.restart_patience, joint_limits, robot.m, rot_rows=rotation_rows(robot)
    )
    last = opts.kernel_tuple(
        opts.restart_patience, joint_limits, robot.m, last=True, rot_rows=rotation_rows(robot)
    )
    tries = opts.restarts if opts.max_iter > 0 else 0  # (no attempt can iterate: none is made)
    q, iterations, codes, error = fast.restarts_kernel(
        robot, q, goals, (first, again, last), tries, start_key(opts.seed)
    )
    return Attempt(q, iterations, codes, error, np.zeros(q.shape[0], dtype=int))


def _result(
    robot: Robot,
    best: Attempt,
    lead: tuple[int, ...],
    seconds: float,
    opts: SolveOptions,
    xf: np.ndarray,
) -> SolveResult:
    """The :class:`SolveResult` with the tasks' leading shape ``lead``."""
    parts = None
    if opts.test == "parts" or robot.pose:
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
        test=opts.test,
        position_error=None if parts is None else parts[0].reshape(lead),
        rotation_error=None if parts is None else parts[1].reshape(lead),
    )
