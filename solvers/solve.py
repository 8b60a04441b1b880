"""The iterative IK solver: ``q <- q + xi J^T B e`` until ``|e| <= tol``."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from ..models import InvalidInputError, Robot
from . import fast
from .direction import limited_direction, method_direction
from .methods import ALPHAS, Method, adaptive_damping, get_method
from .step import check_step, step_coefficient

__all__ = ["DEFAULT_METHOD", "STATUSES", "SolveResult", "solve"]

#: Final statuses of a task.
STATUSES = ("converged", "max_iter", "stalled", "singular", "limit")

#: Implementations of the iteration: ``auto`` picks the compiled one where it applies.
ENGINES = ("auto", "numpy", "numba")

#: Progress that counts for ``patience`` (1 %; one constant for both engines).
STALL_RTOL = fast.STALL_RTOL

#: Patience of a restart attempt (a random start that stops progressing is cheaper to replace).
RESTART_PATIENCE = 10

#: Status names by the compiled kernel's codes.
_CODES = ("converged", "max_iter", "stalled", "singular", "limit")

_CODE_NAMES = np.array(_CODES, dtype="<U9")

#: The method ``solve`` uses when none is given (see :func:`solve`).
DEFAULT_METHOD = "levenberg"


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
    """

    q: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    error: np.ndarray
    seconds: float
    fallbacks: np.ndarray | None = None
    trajectory: np.ndarray | None = field(default=None, repr=False)
    task_trajectory: np.ndarray | None = field(default=None, repr=False)

    @property
    def converged(self) -> np.ndarray:
        """True where the status is ``converged``."""
        return np.asarray(self.status == "converged")

    @property
    def success_rate(self) -> float:
        """Fraction of tasks that converged."""
        return float(np.mean(self.converged))


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise InvalidInputError(f"`{name}` must be a positive number, got {value!r}")
    return value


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
    tol: float = 1e-6,
    max_iter: int | None = None,
    joint_limits: bool = True,
    backtrack: bool | None = None,
    patience: int | None = None,
    fallback: str | None = None,
    record: bool = False,
    restarts: int = 0,
    seed: int | None = None,
    engine: str = "auto",
) -> SolveResult:
    """Solve ``k(q) = goal`` from ``q0`` with one of the paper's methods.

    Each iteration computes ``e = goal - k(q)``, ``M = J J^T``, the method's ``B`` and
    ``dq = xi J^T B e`` with ``xi`` from the step rule (:mod:`jacobian_ik.solvers.step`).
    Many tasks are solved at once: ``q0`` of shape ``(N, n)`` and ``goal`` of shape ``(N, m)``
    (any broadcastable leading axes) run in lockstep, each task frozen once it has finished.

    With nothing but ``tol`` given, the robust practical default is used: damped least
    squares (``levenberg``) with error-scaled damping ``lambda = |e|^2 / 2`` (Sugihara's
    ``E = e^T e / 2``: large far from the goal, vanishing near it, so the last steps are
    Gauss-Newton steps), the
    full step, and backtracking (``xi`` halved up to 10 times while the actual error grows).
    The paper's experiments (``jacobian-ik reproduce``) instead pass their settings explicitly:
    a method, ``step=0.0005`` and no backtracking.

    Joint limits: after every update the limited joints are clipped into their range
    (projection onto the box); unlimited revolute joints are left unwrapped.

    Args:
        robot: A robot from :func:`jacobian_ik.models.load`.
        q0: Initial configurations ``(..., n)`` [rad, m]; must lie within the joint limits
            when ``joint_limits``.
        goal: Goal task positions ``(..., m)``.
        method: A method name of :data:`jacobian_ik.solvers.METHODS`; None for the default.
        alpha: For ``approx1``/``approx2``: ``"a1"``..``"a5"`` or a positive number (default
            ``"a1"``, the pessimistic value that always preserves convergence).
        damping: lambda of ``levenberg``/``lm``: a positive number or ``"adaptive"``
            (``|e|^2 / 2``, the default).
        step: Bound on each step (None: the full step).
        step_space: ``"task"`` (bound the predicted task motion ``|J dq|``) or ``"joint"``
            (bound ``|dq|``).
        tol: Stop when ``|e| <= tol`` (Euclidean norm over all task coordinates).
        max_iter: Iteration cap (default 500 for full steps, 200 000 for bounded steps).
        joint_limits: Clip the limited joints into range after each step.
        backtrack: Halve ``xi`` while the actual error grows (default: on for full steps,
            off for bounded steps).
        patience: A task whose error has not fallen below ``1 - STALL_RTOL`` (99 %) of its
            value at the last such improvement for this many iterations is
            ``stalled`` (or ``limit`` when a joint sits at a limit). Default 30 for full steps,
            20 000 for bounded steps.
        fallback: A method (e.g. ``"transpose"``) used for one step wherever ``method``'s
            step would not shorten the distance (``<e, M B e> <= 0``), as the paper advises
            for mLM. Without it such a task ends ``stalled``.
        record: Keep the trajectories.
        restarts: Re-solve each task that did not converge from up to this many random
            configurations within the limits (drawn from ``seed``). Off by default: a local
            method that ends at a joint limit usually needs another arm branch, and only a new
            start finds it. ``iterations`` then counts all attempts. With restarts every attempt
            (the first one too, unless ``patience`` is given) gives up after
            ``RESTART_PATIENCE`` (10) iterations without 1 % progress: a start that stops
            progressing is cheaper to replace than to wait on.
        seed: Seed of the restart configurations.
        engine: ``"auto"`` (the compiled kernels of :mod:`jacobian_ik.solvers.fast` where they
            apply: numba installed, analytic kinematics, ``levenberg``/``lm``, the full step, no
            fallback, no recording; numpy otherwise), ``"numpy"`` (the reference
            implementation) or ``"numba"`` (raise if the kernel does not apply).

    Returns:
        A :class:`SolveResult`. An unreachable goal ends as ``stalled``, ``limit`` or
        ``max_iter``, never ``converged``; nothing returned is NaN or inf.
    """
    t_start = time.perf_counter()
    name = DEFAULT_METHOD if method is None else method
    meth = get_method(name)
    if alpha is None:
        alpha = "a1"
    elif not meth.uses_alpha:
        raise InvalidInputError(f"`alpha` applies to approx1/approx2 only, not {name!r}")
    elif isinstance(alpha, str) and alpha not in ALPHAS:
        raise InvalidInputError(f"unknown alpha {alpha!r}; known: {', '.join(ALPHAS)}")
    if damping is None:
        damping = "adaptive"
    adaptive = isinstance(damping, str)
    if adaptive and damping != "adaptive":
        raise InvalidInputError(
            f"`damping` must be a positive number or 'adaptive', got {damping!r}"
        )
    if not adaptive:
        _check_positive("damping", float(damping))
    check_step(step, step_space)
    fallback_meth = None if fallback is None else get_method(fallback)
    tol = _check_positive("tol", tol)
    full = step is None
    if max_iter is None:
        max_iter = 500 if full else 200_000
    if int(max_iter) < 0:
        raise InvalidInputError(f"`max_iter` must be >= 0, got {max_iter!r}")
    max_iter = int(max_iter)
    if backtrack is None:
        backtrack = full
    if patience is None:
        patience = 30 if full else 20_000
        if restarts:  # a start that stops progressing is cheaper to replace than to wait on
            patience = min(patience, RESTART_PATIENCE)

    if engine not in ENGINES:
        raise InvalidInputError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    if isinstance(restarts, bool) or int(restarts) != restarts or restarts < 0:
        raise InvalidInputError(f"`restarts` must be an integer >= 0, got {restarts!r}")
    restarts = int(restarts)
    if record and restarts:
        raise InvalidInputError("`record` keeps one trajectory per task; use restarts=0")
    compiled = (
        engine != "numpy"
        and fast.AVAILABLE
        and fast.kernel_spec(robot) is not None
        and name in ("levenberg", "lm")
        and full
        and fallback_meth is None
        and not record
    )
    if engine == "numba" and not compiled:
        raise InvalidInputError(
            "engine='numba' needs numba, the analytic backend, method levenberg or lm, the full "
            "step (step=None), no fallback and record=False"
        )

    q0 = cast(np.ndarray, robot.check_q(q0, "q0"))
    goal = cast(np.ndarray, robot.check_x(goal, "goal"))
    lead = q0.shape[:-1]
    if goal.shape[:-1] == lead:  # the common case, without broadcasting overhead
        q = q0.reshape(-1, robot.n).copy()
        xf = goal.reshape(-1, robot.m)
    else:
        lead = np.broadcast_shapes(q0.shape[:-1], goal.shape[:-1])
        q = np.broadcast_to(q0, (*lead, robot.n)).reshape(-1, robot.n).copy()
        xf = np.broadcast_to(goal, (*lead, robot.m)).reshape(-1, robot.m)
    joint_limits = bool(joint_limits and robot.limited.any())
    bound_lo, bound_hi = _limit_bounds(robot)
    if joint_limits and ((q < bound_lo).any() or (q > bound_hi).any()):
        lo, hi = np.round(robot.lower, 4).tolist(), np.round(robot.upper, 4).tolist()
        raise InvalidInputError(
            f"`q0` must lie within the joint limits of {robot.name!r} (lower {lo}, upper {hi})"
        )
    n_tasks = q.shape[0]

    def options(patience: int) -> tuple:
        return fast.kernel_options(
            tol=tol,
            max_iter=max_iter,
            patience=patience,
            adaptive=adaptive,
            damping=1.0 if adaptive else float(damping),
            lm=name == "lm",
            joint_limits=joint_limits,
            backtrack=bool(backtrack),
        )

    def iterate(q_start: np.ndarray, goals: np.ndarray, patience: int, record: bool) -> tuple:
        return _iterate(
            robot,
            meth,
            q_start,
            goals,
            alpha,
            damping,
            adaptive,
            step,
            step_space,
            tol,
            max_iter,
            joint_limits,
            bool(backtrack),
            patience,
            fallback_meth,
            record,
            full,
        )

    if compiled:
        q, iterations, codes, final_err = fast.solve_kernel(robot, q, xf, options(patience))
        status = _CODE_NAMES[codes]
        fallbacks = np.zeros(n_tasks, dtype=int)
        traj_q: list[np.ndarray] = []
        traj_x: list[np.ndarray] = []
    else:
        q, iterations, status, fallbacks, traj_q, traj_x = iterate(q, xf, patience, record)
        final_err = np.linalg.norm(xf - robot.fk(q), axis=-1)

    bad = np.flatnonzero(status != "converged") if restarts else np.zeros(0, dtype=int)
    if bad.size:
        patience = min(patience, RESTART_PATIENCE)
        # every failed task gets its own list of start configurations, drawn at once, so the
        # compiled and numpy paths try the same starts; the attempt with the smallest final
        # error is kept (a converged one ends the list)
        starts = robot.random_q(np.random.default_rng(seed), (bad.size, restarts))
        if compiled:
            q_b, it_b, codes_b, err_b = fast.restart_kernel(
                robot, starts, xf[bad], options(patience)
            )
            better = err_b < final_err[bad]
            keep = bad[better]
            q[keep], status[keep], final_err[keep] = (
                q_b[better],
                _CODE_NAMES[codes_b[better]],
                err_b[better],
            )
            iterations[bad] += it_b
        else:
            todo = np.arange(bad.size)
            for r in range(restarts):
                if todo.size == 0:
                    break
                rows = bad[todo]
                q_r, it_r, st_r, fb_r, _, _ = iterate(
                    starts[todo, r].copy(), xf[rows], patience, False
                )
                err_r = np.linalg.norm(xf[rows] - robot.fk(q_r), axis=-1)
                better = (st_r == "converged") | (err_r < final_err[rows])
                keep = rows[better]
                q[keep], status[keep], final_err[keep] = q_r[better], st_r[better], err_r[better]
                iterations[rows] += it_r
                fallbacks[rows] += fb_r
                todo = todo[st_r != "converged"]

    shape_q = (*lead, robot.n)
    trajectory = task_trajectory = None
    if record:
        trajectory = np.moveaxis(np.stack(traj_q), 0, -2).reshape(*lead, -1, robot.n)
        task_trajectory = np.moveaxis(np.stack(traj_x), 0, -2).reshape(*lead, -1, robot.m)
    return SolveResult(
        q=q.reshape(shape_q),
        iterations=iterations.reshape(lead),
        status=status.reshape(lead),
        error=final_err.reshape(lead),
        seconds=time.perf_counter() - t_start,
        fallbacks=fallbacks.reshape(lead),
        trajectory=trajectory,
        task_trajectory=task_trajectory,
    )


def _limit_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The joint limits with 1e-12 slack, +-inf for unlimited joints (cached on the robot)."""
    cached = robot.__dict__.get("_limit_bounds")
    if cached is None:
        lo = np.where(robot.limited, robot.lower - 1e-12, -np.inf)
        hi = np.where(robot.limited, robot.upper + 1e-12, np.inf)
        cached = robot.__dict__["_limit_bounds"] = (lo, hi)
    return cached


def _iterate(
    robot: Robot,
    meth: Method,
    q: np.ndarray,
    xf: np.ndarray,
    alpha: str | float,
    damping: float | str,
    adaptive: bool,
    step: float | None,
    step_space: str,
    tol: float,
    max_iter: int,
    joint_limits: bool,
    backtrack: bool,
    patience: int,
    fallback_meth: Method | None,
    record: bool,
    full: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[np.ndarray], list[np.ndarray]]:
    """The numpy reference loop: all tasks in lockstep, each frozen once finished."""
    n_tasks = q.shape[0]
    x, jac = robot.fk_jacobian(q)
    err = np.linalg.norm(xf - x, axis=-1)
    iterations = np.zeros(n_tasks, dtype=int)
    fallbacks = np.zeros(n_tasks, dtype=int)
    status = np.full(n_tasks, "max_iter", dtype="<U9")
    active = err > tol
    status[~active] = "converged"
    best = err.copy()
    since_best = np.zeros(n_tasks, dtype=int)
    traj_q = [q.copy()] if record else []
    traj_x = [x.copy()] if record else []

    for _ in range(max_iter):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        qa, ja = q[idx], jac[idx]
        e = xf[idx] - x[idx]
        lam = adaptive_damping(err[idx]) if adaptive else float(damping)
        if joint_limits:
            mm, ok, d, u, past_limit = limited_direction(meth, robot, qa, ja, e, alpha, lam)
            status[idx[past_limit]] = "limit"
        else:
            mm, ok, d, u = method_direction(meth, ja, e, alpha, lam)
        if not np.all(ok):
            bad = idx[~ok]
            status[bad] = np.where(status[bad] == "limit", "limit", "singular")
            active[bad] = False
        scale = meth.scale(mm, alpha) if full else None  # only the full step uses it
        xi = step_coefficient(e, d, u, scale, step, step_space)
        xi = np.where(ok, xi, 0.0)
        if fallback_meth is not None:
            # the paper's advice (section 3): where the method would not descend, take one
            # step of a method that always does (the transpose)
            rows = np.flatnonzero(ok & (xi <= 0))
            if rows.size:
                if joint_limits:
                    mf, okf, df, uf, _ = limited_direction(
                        fallback_meth, robot, qa[rows], ja[rows], e[rows], "a1", 1.0
                    )
                else:
                    mf, okf, df, uf = method_direction(fallback_meth, ja[rows], e[rows], "a1", 1.0)
                xf_ = step_coefficient(
                    e[rows],
                    df,
                    uf,
                    fallback_meth.scale(mf, "a1") if full else None,
                    step,
                    step_space,
                )
                d[rows], xi[rows] = df, np.where(okf, xf_, 0.0)
                fallbacks[idx[rows]] += 1

        q_new = qa + xi[:, None] * d
        if joint_limits:
            q_new = robot.clip(q_new)
        x_new, j_new = robot.fk_jacobian(q_new)
        err_new = np.linalg.norm(xf[idx] - x_new, axis=-1)
        if backtrack:
            for _halving in range(10):
                worse = (err_new > err[idx]) & (xi > 0)
                if not np.any(worse):
                    break
                xi = np.where(worse, 0.5 * xi, xi)
                w = np.flatnonzero(worse)
                qw = qa[w] + xi[w, None] * d[w]
                if joint_limits:
                    qw = robot.clip(qw)
                xw, jw = robot.fk_jacobian(qw)
                q_new[w], x_new[w], j_new[w] = qw, xw, jw
                err_new[w] = np.linalg.norm(xf[idx[w]] - xw, axis=-1)
            worse = err_new > err[idx]
            xi = np.where(worse, 0.0, xi)
            q_new[worse], x_new[worse], j_new[worse] = qa[worse], x[idx[worse]], ja[worse]
            err_new[worse] = err[idx[worse]]

        moving = ok & (xi > 0)
        q[idx], x[idx], jac[idx], err[idx] = q_new, x_new, j_new, err_new
        iterations[idx[moving]] += 1

        improved = err[idx] < best[idx] * (1.0 - STALL_RTOL)
        best[idx] = np.where(improved, err[idx], best[idx])
        since_best[idx] = np.where(improved, 0, since_best[idx] + 1)
        done = err[idx] <= tol
        status[idx[done & ok]] = "converged"
        stuck = ok & ~done & (~moving | (since_best[idx] >= patience))
        if np.any(stuck):
            s = idx[stuck]
            at_limit = np.any(
                robot.limited & ((q[s] <= robot.lower + 1e-9) | (q[s] >= robot.upper - 1e-9)),
                axis=-1,
            )
            status[s] = np.where(at_limit, "limit", "stalled")
        active[idx[(done | stuck) & ok]] = False
        if record:
            traj_q.append(q.copy())
            traj_x.append(x.copy())

    return q, iterations, status, fallbacks, traj_q, traj_x
