"""The numpy reference loop of :func:`jacobian_ik.solvers.solve`: all tasks in lockstep.

Each iteration: ``e = x_f - k(q)``, the method's direction ``d = J^T B e`` with the joints at a
limit locked, ``xi`` from the step rule (optionally a fallback method where the method would
not descend), the update (clipped into the limits), backtracking, then the status rules of
:mod:`.rules`. The compiled kernel (:mod:`.kernel`) repeats this for the options it supports.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..models import MAX_ABS, Robot
from . import rules
from .direction import limited_direction, method_direction
from .limits import blocking, into_limits
from .methods import Method, adaptive_damping
from .step import step_coefficient

if TYPE_CHECKING:
    from .solver import Solver

__all__ = ["Attempt", "iterate", "passes", "rotation_rows"]


class Attempt(NamedTuple):
    """Outcome of one attempt over ``N`` tasks (either engine).

    Attributes:
        q: Final configurations ``(N, n)``.
        iterations: Updates applied ``(N,)``.
        status: Status codes of :data:`rules.STATUSES` ``(N,)``.
        error: Final distances ``(N,)``.
        fallbacks: Fallback steps ``(N,)``.
        trajectory: With ``record``, the configurations after each iteration.
        task_trajectory: With ``record``, the task positions after each iteration.
    """

    q: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    error: np.ndarray
    fallbacks: np.ndarray
    trajectory: list[np.ndarray] | None = None
    task_trajectory: list[np.ndarray] | None = None


@dataclass
class _State:
    """The loop's per-task arrays (updated in place)."""

    q: np.ndarray
    x: np.ndarray
    jac: np.ndarray
    err: np.ndarray
    active: np.ndarray
    status: np.ndarray
    best: np.ndarray
    since_best: np.ndarray
    iterations: np.ndarray
    fallbacks: np.ndarray
    traj_q: list[np.ndarray] = field(default_factory=list)
    traj_x: list[np.ndarray] = field(default_factory=list)


def rotation_rows(robot: Robot) -> int:
    """The number of the task's rotation rows (an angle, or a pose's rotation vector), which
    come last in every task of the package (:meth:`.tolerance.Tolerance.part_tolerances`' test)."""
    kinds = [row.kind in ("rot", "rotvec") for row in robot.spec.task]
    count = sum(kinds)
    assert not any(kinds[: len(kinds) - count]), "rotation rows come last"
    return count


def passes(robot: Robot, opts: Solver, x: np.ndarray, xf: np.ndarray, err: np.ndarray):
    """Where the tasks at ``x`` (goals ``xf``, distances ``err``) pass the convergence test:
    ``err <= tol``, or (:attr:`.tolerance.Tolerance.test` ``"parts"``) the position rows within
    ``tol_pos`` and the rotation rows within ``tol_rot``."""
    if opts.tolerance.test == "norm":
        return err <= opts.tolerance.tol
    tol_pos, tol_rot = opts.tolerance.part_tolerances()
    e = robot.task_error(x, xf)
    k = e.shape[-1] - rotation_rows(robot)
    pos = np.sqrt(np.sum(e[..., :k] ** 2, axis=-1))
    rot = np.sqrt(np.sum(e[..., k:] ** 2, axis=-1))
    return (pos <= tol_pos) & (rot <= tol_rot)


def _start(robot: Robot, q: np.ndarray, xf: np.ndarray, opts: Solver) -> _State:
    n_tasks = q.shape[0]
    x, jac = robot.fk_jacobian(q)
    err = np.linalg.norm(robot.task_error(x, xf), axis=-1)
    active = ~passes(robot, opts, x, xf, err)
    status = np.full(n_tasks, rules.MAX_ITER, dtype=np.int64)
    status[~active] = rules.CONVERGED
    st = _State(
        q=q,
        x=x,
        jac=jac,
        err=err,
        active=active,
        status=status,
        best=err.copy(),
        since_best=np.zeros(n_tasks, dtype=int),
        iterations=np.zeros(n_tasks, dtype=int),
        fallbacks=np.zeros(n_tasks, dtype=int),
    )
    if opts.record:
        st.traj_q.append(q.copy())
        st.traj_x.append(x.copy())
    return st


def iterate(
    robot: Robot,
    opts: Solver,
    q: np.ndarray,
    xf: np.ndarray,
    patience: int,
    joint_limits: bool,
    limit_rtol: float = rules.STALL_RTOL,
) -> Attempt:
    """Run the loop on ``q (N, n)`` (modified in place) towards ``xf (N, m)``.

    Args:
        robot: The kinematics.
        opts: The solver's settings.
        q: Start configurations.
        xf: Goals.
        patience: This attempt's patience.
        joint_limits: Clip and lock the limited joints (the robot has some and the options ask).
        limit_rtol: The progress that counts for ``patience`` while a limited joint sits at a
            bound (:meth:`Solver.limit_rtol`; elsewhere ``rules.STALL_RTOL``).
    """
    st = _start(robot, q, xf, opts)
    meth, fallback = opts.method, opts.fallback
    for _ in range(opts.max_iter):
        idx = np.flatnonzero(st.active)
        if idx.size == 0:
            break
        stall = (patience, limit_rtol)
        _iteration(robot, opts, meth, fallback, st, idx, xf, stall, joint_limits)
        if opts.record:
            st.traj_q.append(st.q.copy())
            st.traj_x.append(st.x.copy())
    error = np.linalg.norm(robot.task_error(st.x, xf), axis=-1)  # st.x is k(st.q)
    traj = (st.traj_q, st.traj_x) if opts.record else (None, None)
    return Attempt(st.q, st.iterations, st.status, error, st.fallbacks, *traj)


def _iteration(
    robot: Robot,
    opts: Solver,
    meth: Method,
    fallback: Method | None,
    st: _State,
    idx: np.ndarray,
    xf: np.ndarray,
    stall: tuple[int, float],
    joint_limits: bool,
) -> None:
    """One update of the active tasks ``idx`` (``stall``: the patience and the limit_rtol)."""
    qa, ja = st.q[idx], st.jac[idx]
    e = robot.task_error(st.x[idx], xf[idx])
    lam = adaptive_damping(st.err[idx]) if meth.adaptive else float(meth.damping)
    direction = _direction(robot, meth, meth.alpha, qa, ja, e, lam, joint_limits)
    mm, ok, d, u, past_limit = direction
    st.status[idx[past_limit]] = rules.LIMIT
    if not np.all(ok):
        bad = idx[~ok]
        st.status[bad] = np.where(st.status[bad] == rules.LIMIT, rules.LIMIT, rules.SINGULAR)
        st.active[bad] = False
    scale = meth.scale(mm, meth.alpha) if opts.step.full else None  # only the full step uses it
    xi = step_coefficient(e, d, u, scale, opts.step.size, opts.step.space)
    xi = np.where(ok, xi, 0.0)
    if fallback is not None:
        _fallback(robot, opts, fallback, st, idx, qa, ja, e, ok, d, xi, joint_limits)
    q_new, x_new, j_new, err_new = _update(robot, qa, d, xi, xf[idx], joint_limits)
    if opts.backtrack:
        xi = _backtrack(robot, st, idx, xf, d, xi, (q_new, x_new, j_new, err_new), joint_limits)
    moving = ok & (xi > 0) & np.any(q_new != qa, axis=-1)  # an update that moved q
    st.q[idx], st.x[idx], st.jac[idx], st.err[idx] = q_new, x_new, j_new, err_new
    st.iterations[idx[moving]] += 1
    done = passes(robot, opts, x_new, xf[idx], err_new)
    _settle(robot, done, stall, st, idx, ok, moving, joint_limits)


def _direction(
    robot: Robot,
    meth: Method,
    alpha: str | float,
    q: np.ndarray,
    J: np.ndarray,
    e: np.ndarray,
    lam: float | np.ndarray,
    joint_limits: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """M, ok, d, u and past_limit (all False without joint limits)."""
    if joint_limits:
        return limited_direction(meth, robot, q, J, e, alpha, lam, atol=rules.LOCK_ATOL)
    mm, ok, d, u = method_direction(meth, J, e, alpha, lam)
    return mm, ok, d, u, np.zeros(ok.shape, dtype=bool)


def _fallback(
    robot: Robot,
    opts: Solver,
    fallback: Method,
    st: _State,
    idx: np.ndarray,
    qa: np.ndarray,
    ja: np.ndarray,
    e: np.ndarray,
    ok: np.ndarray,
    d: np.ndarray,
    xi: np.ndarray,
    joint_limits: bool,
) -> None:
    """The paper's advice (section 3): where the method would not descend (an uphill direction,
    ``xi = 0``, or a step too small to change q in floating point), take one step of a method
    that always does (the transpose); updates ``d`` and ``xi`` in place."""
    still = np.all(qa + xi[:, None] * d == qa, axis=-1)
    rows = np.flatnonzero(ok & ((xi <= 0) | still))
    if rows.size == 0:
        return
    mf, okf, df, uf, _ = _direction(
        robot, fallback, "a1", qa[rows], ja[rows], e[rows], 1.0, joint_limits
    )
    scale = fallback.scale(mf, "a1") if opts.step.full else None
    xi_f = step_coefficient(e[rows], df, uf, scale, opts.step.size, opts.step.space)
    d[rows], xi[rows] = df, np.where(okf, xi_f, 0.0)
    st.fallbacks[idx[rows]] += 1


def _update(
    robot: Robot, qa: np.ndarray, d: np.ndarray, xi: np.ndarray, xf: np.ndarray, limits: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``q + xi d`` (clipped into the limits), its k(q), J(q) and distance to ``xf``.

    A step that would take a joint beyond ``MAX_ABS`` (a near-singular method's joint motion)
    is not taken: that task stays where it is (and ends ``stalled``).
    """
    q_new = qa + xi[:, None] * d
    if limits:
        q_new = into_limits(robot, q_new)
    wild = ~np.all(np.abs(q_new) <= MAX_ABS, axis=-1)
    if wild.any():
        q_new[wild] = qa[wild]
    x_new, j_new = robot._fk_jacobian(q_new)  # finite and within MAX_ABS by construction
    return q_new, x_new, j_new, np.linalg.norm(robot.task_error(x_new, xf), axis=-1)


def _backtrack(
    robot: Robot,
    st: _State,
    idx: np.ndarray,
    xf: np.ndarray,
    d: np.ndarray,
    xi: np.ndarray,
    new: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    joint_limits: bool,
) -> np.ndarray:
    """Halve ``xi`` while the error grows (at most HALVINGS times), else keep the old point.

    Updates the trial point ``new = (q, x, J, err)`` in place and returns the final ``xi``.
    """
    q_new, x_new, j_new, err_new = new
    qa, err = st.q[idx], st.err[idx]
    for _halving in range(rules.HALVINGS):
        worse = (err_new > err) & (xi > 0)
        if not np.any(worse):
            break
        xi = np.where(worse, 0.5 * xi, xi)
        w = np.flatnonzero(worse)
        q_new[w], x_new[w], j_new[w], err_new[w] = _update(
            robot, qa[w], d[w], xi[w], xf[idx[w]], joint_limits
        )
    worse = err_new > err
    xi = np.where(worse, 0.0, xi)
    q_new[worse], x_new[worse], j_new[worse] = qa[worse], st.x[idx[worse]], st.jac[idx[worse]]
    err_new[worse] = err[worse]
    return xi


def _settle(
    robot: Robot,
    done: np.ndarray,
    stall: tuple[int, float],
    st: _State,
    idx: np.ndarray,
    ok: np.ndarray,
    moving: np.ndarray,
    joint_limits: bool,
) -> None:
    """Patience bookkeeping and the final statuses of the tasks that finished this iteration
    (``limit`` only where the limits are enforced). ``stall`` is (patience, limit_rtol): the
    progress that counts is ``limit_rtol`` of the error while a limited joint sits at a bound,
    else ``rules.STALL_RTOL``."""
    patience, limit_rtol = stall
    err = st.err[idx]
    rtol: float | np.ndarray = rules.STALL_RTOL
    at_limit = None  # (per task of idx, formed only where a rule needs it)
    if joint_limits and limit_rtol != rules.STALL_RTOL:
        at_limit = _at_limit(robot, st.q[idx])
        rtol = np.where(at_limit, limit_rtol, rules.STALL_RTOL)
    improved = err < st.best[idx] * (1.0 - rtol)
    st.best[idx] = np.where(improved, err, st.best[idx])
    st.since_best[idx] = np.where(improved, 0, st.since_best[idx] + 1)
    st.status[idx[done & ok]] = rules.CONVERGED
    stuck = ok & ~done & (~moving | (st.since_best[idx] >= patience))
    if np.any(stuck) and not joint_limits:
        st.status[idx[stuck]] = rules.STALLED
    elif np.any(stuck):
        s = idx[stuck]
        near = _at_limit(robot, st.q[s]) if at_limit is None else at_limit[stuck]
        st.status[s] = np.where(near, rules.LIMIT, rules.STALLED)
    st.active[idx[(done | stuck) & ok]] = False


def _at_limit(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Per task of ``q (K, n)``: a blocking joint (:func:`.limits.blocking`) within
    ``rules.AT_LIMIT_ATOL`` of a bound."""
    near = rules.AT_LIMIT_ATOL
    at = (q <= robot.lower + near) | (q >= robot.upper - near)
    return np.any(blocking(robot) & at, axis=-1)
