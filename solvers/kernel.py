"""The compiled (numba) kernel of :class:`jacobian_ik.solvers.Solver`, and the choice of engine.

The numpy loop in :mod:`.loop` is the reference: this module repeats its algorithm line for line
(every method of :data:`.kernel_methods.METHOD_CODES` through :mod:`.kernel_methods`,
error-scaled or fixed damping, the full step ``xi = min(scale, xi*)`` or a step bounded in joint
or task space, backtracking, joint-limit clipping with the active set, patience, the same
statuses, recorded paths) for a robot's compiled kinematics (:mod:`jacobian_ik.models.jit`),
one task per loop iteration. Its settings arrive in one :class:`KernelOptions` per attempt (each
settings object writes its own fields, :meth:`Solver.kernel_options`), the rules (tolerances,
halvings, guards) among them; the status codes are :mod:`.rules`'. The tests compare both
engines task by task over the option grid; differences are rounding only (a 2x2/3x3 adjugate
inverse and plain matrix products here, LAPACK and BLAS there).

:func:`choose_engine` decides which engine runs a solve (``engine="auto"``: this kernel when numba
is installed, the robot has compiled kinematics and the settings are ones the kernel supports);
the restart policy (starts, which attempt is kept) is :mod:`.restarts`', for both engines.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, NamedTuple, get_type_hints

import numpy as np

from ..models import InvalidInputError, Robot
from ..models.checks import MAX_ABS
from ..models.jit import AVAILABLE, kernel_spec, nb
from .kernel_methods import METHOD_CODES
from .limits import TWO_PI, blocking
from .restarts import keeps_compiled, uniform_compiled
from .rules import CONVERGED, LIMIT, MAX_ITER, SINGULAR, STALLED

if TYPE_CHECKING:
    from .solver import Solver

__all__ = [
    "AVAILABLE",
    "PACES",
    "Engine",
    "KernelOptions",
    "Pace",
    "choose_engine",
    "kernel_spec",
    "pin_driver",
    "restarts_kernel",
    "solve_kernel",
]

#: The largest recorded paths the kernel keeps (``record=True``: ``max_iter + 1`` rows of q and
#: k(q) per task, allocated up front); a larger recording runs the numpy loop, which grows its
#: lists only as long as the tasks run.
RECORD_MAX_BYTES = 1 << 28

#: Tasks per chunk handed to a thread by the parallel loop.
CHUNK = 4

#: Tasks below this count run serially (thread start-up costs more than it saves).
PARALLEL_MIN = 64

#: Rows between two threads' work buffers (:func:`_work_buffers`): 64 bytes at least.
PAD = 64


class KernelOptions(NamedTuple):
    """The settings of one attempt as the kernel reads them (by name; a numba named tuple).

    Written by the settings objects (:meth:`Solver.kernel_options`): the method
    (:meth:`.methods.Method.kernel_fields`: ``code``, ``adaptive``, ``damping``, ``alpha``,
    ``by_trace``), the step rule (:meth:`.step.Step.kernel_fields`), the convergence test
    (:meth:`.tolerance.Tolerance.kernel_fields`), the fixed rules (:data:`.rules.KERNEL_RULES`
    and the methods' guards), and the attempt (``max_iter``, ``patience``, ``joint_limits``,
    ``backtrack``, ``limit_rtol``, ``rot_rows``).
    """

    tol: float  #: ``|e| <= tol`` (the norm test)
    max_iter: int
    patience: int
    adaptive: bool  #: damping is the scale of ``|e|^2``, else the fixed lambda
    damping: float
    code: int  #: the method's index in :data:`.kernel_methods.METHOD_CODES`
    joint_limits: bool
    backtrack: bool
    alpha: float  #: :func:`.kernel_methods.alpha_spec`'s value
    by_trace: bool  #: alpha is ``alpha / tr M``
    step: float  #: the step bound; -1: the full step
    joint_step: bool  #: the bound is on ``|dq|`` (else ``|J dq|``)
    lock_atol: float
    at_limit_atol: float
    halvings: int
    tiny: float
    stall_rtol: float
    lock_push_rtol: float
    singular_rtol: float
    tiny_trace: float
    limit_rtol: float  #: the progress that counts while a joint sits at a limit
    tol_pos: float  #: the parts test's position bound; -1: the norm test
    tol_rot: float
    rot_rows: int  #: the task's trailing rotation rows


class Engine(NamedTuple):
    """Which engine runs a solve (``"numba"`` or ``"numpy"``) and why the kernel does not
    (empty when it runs)."""

    name: str
    blockers: tuple[str, ...]


def _blockers(solver: Solver, robot: Robot, n_tasks: int) -> list[str]:
    """The reasons the kernel cannot run ``solver`` on ``n_tasks`` tasks of ``robot``."""
    found = []
    method = solver.method
    if method.name not in METHOD_CODES:
        found.append(f"method={method.name!r}")
    if method.uses_alpha and method.alpha == "a5":
        found.append("alpha='a5'")
    if solver.fallback is not None:
        found.append(f"fallback={solver.fallback.name!r}")
    width = robot.n + robot.m
    if solver.record and n_tasks * (solver.max_iter + 1) * width * 8 > RECORD_MAX_BYTES:
        found.append(f"record=True with {n_tasks} x {solver.max_iter + 1} rows")
    if not AVAILABLE:
        found.append("no numba (not installed, or JACOBIAN_IK_DISABLE_NUMBA set)")
    elif kernel_spec(robot) is None:
        found.append(f"robot {robot.name!r} with the {robot.backend!r} backend")
    return found


def choose_engine(solver: Solver, robot: Robot, n_tasks: int) -> Engine:
    """The engine that runs ``solver`` on ``n_tasks`` tasks of ``robot``: ``engine="numpy"``
    the reference loop; ``"auto"`` this kernel where nothing blocks it, else numpy;
    ``"numba"`` the kernel, or InvalidInputError naming what blocks it."""
    if solver.engine == "numpy":
        return Engine("numpy", ("engine='numpy'",))
    blockers = tuple(_blockers(solver, robot, n_tasks))
    if solver.engine == "numba" and blockers:
        raise InvalidInputError(
            f"engine='numba' cannot run: {'; '.join(blockers)} (the kernel runs "
            f"{'/'.join(METHOD_CODES)} with compiled kinematics, alpha a1-a4 or a "
            "number, no fallback, and records up to kernel.RECORD_MAX_BYTES; engine='auto' "
            "falls back to numpy)"
        )
    return Engine("numpy" if blockers else "numba", blockers)


if nb is not None:
    from numba import types

    from ..models.jit import FKJ_ADDRESS, as_fkj, lazy_njit
    from .kernel_methods import (
        LEVENBERG,
        LM,
        chol_direction,
        direction,
        dls_direction,
        full_scale,
        lock_columns,
        rotation_residual,
        step_xi,
    )

    _F = types.float64
    _RO_VECTOR = types.Array(_F, 1, "C", readonly=True)

    #: Numba type of the joint limits ``(lower, upper, limited)``.
    LIMITS = types.Tuple(
        (_RO_VECTOR, _RO_VECTOR, types.Array(types.boolean, 1, "C", readonly=True))
    )

    #: Numba type of :class:`KernelOptions` (flat: a parallel loop cannot take a nested tuple).
    OPTIONS = types.NamedTuple(
        tuple(
            {float: _F, int: types.int64, bool: types.boolean}[kind]
            for kind in get_type_hints(KernelOptions).values()
        ),
        KernelOptions,
    )

    #: Numba type of the recorded paths ``(q (N, T + 1, n), x (N, T + 1, m))``: (N, 0, .)
    #: arrays when nothing is recorded.
    PATHS = types.Tuple((_F[:, :, ::1], _F[:, :, ::1]))

    _DRIVER = (
        FKJ_ADDRESS,
        _F[::1],
        _F[:, ::1],
        _F[:, ::1],
        LIMITS,
        OPTIONS,
        types.int64[::1],
        types.int64[::1],
        _F[::1],
    )

    @nb.njit(cache=True, inline="always")
    def _norm_err(goal, x, e):
        """e = the task error from ``x`` to ``goal`` (:meth:`Robot.task_error`: raw differences,
        or for a pose, ``x`` and ``goal`` of 7 entries, the position difference and the rotation
        vector); returns its norm."""
        if x.shape[0] != e.shape[0]:  # a pose: position and quaternion
            for i in range(3):
                e[i] = goal[i] - x[i]
            rotation_residual(goal, x, e)
        else:
            for i in range(x.shape[0]):
                e[i] = goal[i] - x[i]
        s = 0.0
        for i in range(e.shape[0]):
            s += e[i] * e[i]
        return np.sqrt(s)

    @nb.njit(cache=True, inline="always")
    def _passed(e, err, options):
        """The convergence test: ``|e| <= tol``, or (``tol_pos >= 0``) the position rows within
        ``tol_pos`` and the trailing ``rot_rows`` rotation rows within ``tol_rot``."""
        tol, tol_pos, tol_rot, rot_rows = (
            options.tol,
            options.tol_pos,
            options.tol_rot,
            options.rot_rows,
        )
        if tol_pos < 0.0:
            return err <= tol
        m = e.shape[0]
        sp, sr = 0.0, 0.0
        for i in range(m - rot_rows):
            sp += e[i] * e[i]
        for i in range(m - rot_rows, m):
            sr += e[i] * e[i]
        return np.sqrt(sp) <= tol_pos and np.sqrt(sr) <= tol_rot

    @nb.njit(cache=True, inline="always")
    def _wrap(v, lo, hi):
        """:func:`.limits.into_limits` of one wrapping joint: the fewest whole turns that bring
        ``v`` into ``[lo, hi]`` (the same arithmetic)."""
        if v > hi:
            v = v + (-np.ceil((v - hi) / TWO_PI)) * TWO_PI
        elif v < lo:
            v = v + np.ceil((lo - v) / TWO_PI) * TWO_PI
        return min(max(v, lo), hi)

    @nb.njit(cache=True, inline="always")
    def _trial(fkj, par, q, d, xi, lower, upper, limited, joint_limits, qn, xn, Jn, goal, en):
        """The point ``q + xi d`` (clipped) into ``qn``, its k, J, e; returns its error. A point
        with a joint beyond ``MAX_ABS`` is replaced by ``q`` (the step is not taken)."""
        wild = False
        for j in range(q.shape[0]):
            v = q[j] + xi * d[j]
            if joint_limits and limited[j]:
                v = min(max(v, lower[j]), upper[j])
            elif joint_limits and upper[j] - lower[j] > TWO_PI:  # a hinge that wraps
                v = _wrap(v, lower[j], upper[j])
            qn[j] = v
            wild = wild or not abs(v) <= MAX_ABS
        if wild:
            for j in range(q.shape[0]):
                qn[j] = q[j]
        fkj(par, qn, xn, Jn)
        return _norm_err(goal, xn, en)

    @nb.njit(cache=True, inline="always")
    def _accept(q, x, e, J, qn, xn, en, Jn):
        """Copy the trial point into the current one."""
        m, n = J.shape
        for j in range(n):
            q[j] = qn[j]
        for i in range(x.shape[0]):  # (m entries, or 7 for a pose)
            x[i] = xn[i]
        for i in range(m):
            e[i] = en[i]
            for j in range(n):
                J[i, j] = Jn[i, j]

    @nb.njit(cache=True, inline="always")
    def _changed(q, qn):
        """True if the trial point differs from the current one (an update that moves q)."""
        for j in range(q.shape[0]):
            if qn[j] != q[j]:
                return True
        return False

    @nb.njit(cache=True, inline="always")
    def _stuck_status(q, lower, upper, limited, atol):
        """LIMIT if a limited joint lies within ``atol`` of a bound, else STALLED."""
        for j in range(q.shape[0]):
            if limited[j] and (q[j] <= lower[j] + atol or q[j] >= upper[j] - atol):
                return LIMIT
        return STALLED

    @nb.njit(cache=True, inline="always")
    def _record(path, p, q, x):
        """Row ``p`` of the recorded path (nothing when the path has no rows)."""
        pq, px = path
        if pq.shape[0] > 0:
            for j in range(q.shape[0]):
                pq[p, j] = q[j]
            for i in range(x.shape[0]):
                px[p, i] = x[i]

    @nb.njit(cache=True, inline="always")
    def _step_direction(q, J, e, err, limits, options, work):
        """The method's direction at q with the joints at a limit locked: (ok, past a limit,
        xi) as the numpy loop's ``_direction`` and ``step_coefficient``."""
        lower, upper, limited = limits
        adaptive, damping, code = options.adaptive, options.damping, options.code
        joint_limits, value, by_trace = options.joint_limits, options.alpha, options.by_trace
        h, joint = options.step, options.joint_step
        lock_atol, tiny, push_rtol = options.lock_atol, options.tiny, options.lock_push_rtol
        rtol, tiny_trace = options.singular_rtol, options.tiny_trace
        _, _, _, _, _, _, _, M, A, B, be, d, u, cols, _, F, T = work
        lam = max(damping * err * err, tiny) if adaptive else damping  # (damping: the scale)
        meth, buffers, guards = (
            (code, value, by_trace),
            (M, F, A, B, T, be, d, u),
            (rtol, tiny_trace),
        )
        cols[:] = True
        ok, past = False, False
        dls = code == LEVENBERG or code == LM  # unlocked: written out (m <= 3), or Cholesky
        for attempt in range(2):  # one call site of direction (each inlined copy compiles)
            locked = attempt == 1
            # lock only from a direction that was formed: where B is undefined numpy's d is 0
            # (nothing to lock), and this buffer still holds an earlier task's d
            if locked and not (
                ok
                and joint_limits
                and lock_columns(q, d, lower, upper, limited, lock_atol, push_rtol, cols)
            ):
                break
            if not locked and dls and 2 <= e.shape[0] <= 3:  # damped least squares, unlocked
                ok_now = dls_direction(J, e, lam, code == LM, tiny_trace, cols, buffers)
            elif not locked and dls:
                ok_now = chol_direction(J, e, lam, code == LM, tiny_trace, cols, buffers)
            else:
                ok_now = direction(J, e, lam, meth, cols, locked, buffers, guards)
            past = locked and ok and not ok_now  # B defined before locking but not after
            ok = ok_now
        if not ok:
            return False, past, 0.0
        scale = full_scale(code, M, value, by_trace, tiny_trace)
        return True, past, step_xi(e, d, u, scale, h, joint, tiny)

    # Not inlined: the four drivers call one compiled copy (inlined, each driver compiled its
    # own, minutes on a cold cache); without reference counting, as the drivers.
    @nb.njit(cache=True, _nrt=False)
    def _solve_one(fkj, par, q, goal, limits, options, work, path):
        """Solve one task in place (q); returns (iterations, status, error, passes).

        ``limits`` is :data:`LIMITS`, ``options`` :data:`OPTIONS`, ``work`` one thread's
        buffers (:func:`_work_buffers`; nothing is allocated per task), ``path`` this task's
        rows of :data:`PATHS`: row p gets q and k(q) after the p-th pass of the loop (as the
        numpy loop records every lockstep iteration, moving or not).
        """
        lower, upper, limited = limits
        max_iter, patience = options.max_iter, options.patience
        joint_limits, backtrack = options.joint_limits, options.backtrack
        at_limit_atol, halvings = options.at_limit_atol, options.halvings
        stall_rtol, limit_rtol = options.stall_rtol, options.limit_rtol
        x, J, e, qn, xn, Jn, en = work[:7]
        d = work[11]
        fkj(par, q, x, J)
        err = _norm_err(goal, x, e)
        _record(path, 0, q, x)
        if _passed(e, err, options):
            return 0, CONVERGED, err, 0
        iterations, best, since, status = 0, err, 0, MAX_ITER
        for p in range(1, max_iter + 1):
            ok, past, xi = _step_direction(q, J, e, err, limits, options, work)
            status = LIMIT if past else status
            if not ok:
                _record(path, p, q, x)
                return iterations, (LIMIT if status == LIMIT else SINGULAR), err, p
            err_new = _trial(
                fkj, par, q, d, xi, lower, upper, limited, joint_limits, qn, xn, Jn, goal, en
            )
            for _h in range(halvings if backtrack else 0):
                if not (err_new > err and xi > 0.0):
                    break
                xi *= 0.5
                err_new = _trial(
                    fkj, par, q, d, xi, lower, upper, limited, joint_limits, qn, xn, Jn, goal, en
                )
            if backtrack and err_new > err:
                xi = 0.0
            moved = xi > 0.0 and _changed(q, qn)
            if moved:
                _accept(q, x, e, J, qn, xn, en, Jn)
                err = err_new
                iterations += 1
            _record(path, p, q, x)
            rtol = stall_rtol
            if joint_limits and limit_rtol != stall_rtol:
                if _stuck_status(q, lower, upper, limited, at_limit_atol) == LIMIT:
                    rtol = limit_rtol
            improved = err < best * (1.0 - rtol)
            best = err if improved else best
            since = 0 if improved else since + 1
            if _passed(e, err, options):
                return iterations, CONVERGED, err, p
            if not moved or since >= patience:
                if not joint_limits:
                    return iterations, STALLED, err, p
                return iterations, _stuck_status(q, lower, upper, limited, at_limit_atol), err, p
        return iterations, status, err, max_iter

    #: Numba type of one thread's buffers (:func:`_work_buffers`), a leading thread axis.
    WORK = types.Tuple(
        (
            *(_F[:, ::1], _F[:, :, ::1], _F[:, ::1], _F[:, ::1], _F[:, ::1], _F[:, :, ::1]),
            *(_F[:, ::1], _F[:, :, ::1], _F[:, :, ::1], _F[:, :, ::1], _F[:, ::1], _F[:, ::1]),
            *(_F[:, ::1], types.boolean[:, ::1], _F[:, ::1], _F[:, :, ::1], _F[:, :, ::1]),
        )
    )

    @nb.njit(cache=True, inline="always")
    def _thread_work(work, k):
        """Thread ``k``'s buffers (row ``k * PAD`` of every array of ``work``)."""
        x, J, e, qn, xn, Jn, en, M, A, B, be, d, u, cols, qt, F, T = work
        k = k * PAD
        return (
            x[k], J[k], e[k], qn[k], xn[k], Jn[k], en[k], M[k], A[k], B[k], be[k], d[k], u[k],
            cols[k], qt[k], F[k], T[k],
        )  # fmt: skip

    @nb.njit(cache=True, inline="always")
    def _task_path(paths, t):
        """Task t's rows of the recorded paths (no rows when nothing is recorded)."""
        pq, px = paths
        return pq[t], px[t]

    # The drivers run without numba's reference counting (``_nrt=False``): with it, every
    # array value bound inside the iteration loop (row views, the buffers, the limits) costs a
    # call into numba's runtime, several times the arithmetic of a small arm's iteration
    # (measured on the selector's kernel: 1.38 -> 0.35 us per PUMA step). Nothing in them may
    # allocate, hence the per-thread buffers.
    @lazy_njit((*_DRIVER, types.int64[::1], PATHS, WORK), cache=True, _nrt=False)
    def _solve_serial(fk_address, par, q, goal, limits, options, it, st, er, ps, paths, work):
        fkj = as_fkj(fk_address)
        w = _thread_work(work, 0)
        for t in range(q.shape[0]):
            path = _task_path(paths, t)
            it[t], st[t], er[t], ps[t] = _solve_one(
                fkj, par, q[t], goal[t], limits, options, w, path
            )

    @lazy_njit((*_DRIVER, types.int64[::1], PATHS, WORK), cache=True, parallel=True, _nrt=False)
    def _solve_parallel(fk_address, par, q, goal, limits, options, it, st, er, ps, paths, work):
        fkj = as_fkj(fk_address)
        for t in nb.prange(q.shape[0]):
            w = _thread_work(work, nb.get_thread_id())
            path = _task_path(paths, t)
            it[t], st[t], er[t], ps[t] = _solve_one(
                fkj, par, q[t], goal[t], limits, options, w, path
            )

    @nb.njit(cache=True, inline="always")
    def _start(key, t, r, tries, lower, upper, qt):
        """Start ``r`` of task ``t`` into ``qt``: :func:`.restarts.draw_starts`' formula, the
        same bits."""
        n = qt.shape[0]
        base = (np.uint64(t) * np.uint64(tries) + np.uint64(r)) * np.uint64(n)
        for j in range(n):
            u = uniform_compiled(key, base + np.uint64(j))
            qt[j] = lower[j] + (upper[j] - lower[j]) * u

    @nb.njit(cache=True, inline="always")
    def _task_with_restarts(
        t, key, tries, dist, pool, fkj, par, q, goal, limits, first, again, last, it, st, er, w,
        path,
    ):  # fmt: skip
        """Task t: the first attempt from ``q[t]`` (options ``first``), then, unless it
        converged, its ``tries`` starts (:func:`_start`) nearest first (``|k(start) - goal|``,
        ties in drawing order, as :func:`.restarts.nearest_first`; options ``again``, the last
        attempt ``last``) until one converges. ``q[t]``, ``it``, ``st``, ``er`` hold the kept
        attempt (:func:`keeps`, :mod:`.restarts`), ``it`` the iterations of all attempts;
        ``dist`` (``tries``) and ``pool`` (``tries``, n: the starts, each drawn once) are this
        thread's scratch; ``path`` is empty (restarts record nothing)."""
        lower, upper = limits[0], limits[1]
        it[t], st[t], er[t], _ = _solve_one(fkj, par, q[t], goal[t], limits, first, w, path)
        if st[t] == CONVERGED:
            return
        n = q.shape[1]
        x, J, e, qt = w[0], w[1], w[2], w[14]
        for r in range(tries):
            _start(key, t, r, tries, lower, upper, pool[r])
            fkj(par, pool[r], x, J)
            dist[r] = _norm_err(goal[t], x, e)
        for a in range(tries):
            pick, nearest = -1, 0.0
            for r in range(tries):  # the nearest start not yet tried (tried: -1)
                if dist[r] >= 0.0 and (pick < 0 or dist[r] < nearest):
                    pick, nearest = r, dist[r]
            dist[pick] = -1.0
            for j in range(n):
                qt[j] = pool[pick, j]
            these = last if a == tries - 1 else again
            i, s, e_, _ = _solve_one(fkj, par, qt, goal[t], limits, these, w, path)
            it[t] += i
            if keeps_compiled(s, e_, er[t]):
                for j in range(n):
                    q[t, j] = qt[j]
                st[t], er[t] = s, e_
            if s == CONVERGED:
                break

    #: ``(key, tries, dist, pool, fk, par, q, goal, limits, first, again, last, it, st, er,
    #: paths, work)``
    _RESTARTS = (
        *(types.uint64, types.int64, _F[:, ::1], _F[:, :, ::1], FKJ_ADDRESS, _F[::1]),
        *(_F[:, ::1], _F[:, ::1]),
        *(LIMITS, OPTIONS, OPTIONS, OPTIONS, types.int64[::1], types.int64[::1], _F[::1]),
        *(PATHS, WORK),
    )

    @lazy_njit(_RESTARTS, cache=True, _nrt=False)
    def _restarts_serial(
        key, tries, dist, pool, fk, par, q, goal, limits, first, again, last, it, st, er, paths,
        work,
    ):  # fmt: skip
        fkj = as_fkj(fk)
        w = _thread_work(work, 0)
        for t in range(q.shape[0]):
            path = _task_path(paths, t)
            _task_with_restarts(
                t, key, tries, dist[0], pool[0], fkj, par, q, goal, limits, first, again, last,
                it, st, er, w, path,
            )  # fmt: skip

    @lazy_njit(_RESTARTS, cache=True, parallel=True, _nrt=False)
    def _restarts_parallel(
        key, tries, dist, pool, fk, par, q, goal, limits, first, again, last, it, st, er, paths,
        work,
    ):  # fmt: skip
        fkj = as_fkj(fk)
        for t in nb.prange(q.shape[0]):
            k = nb.get_thread_id()
            w, row = _thread_work(work, k), k * PAD
            path = _task_path(paths, t)
            _task_with_restarts(
                t, key, tries, dist[row], pool[row], fkj, par, q, goal, limits, first, again,
                last, it, st, er, w, path,
            )  # fmt: skip


class Pace:
    """Which driver, serial or parallel, is faster on this machine now (the thread policy).

    Two threads on two cores halve a batch's time on a quiet machine, but next to another
    CPU-bound process a parallel call waits for whichever thread the OS has descheduled (a time
    slice is milliseconds, as long as a whole call), and two threads ran at about half the speed
    of one. So each kind of call keeps the seconds per iteration of its last ``WINDOW`` serial
    and parallel calls and takes the driver with the lower mean (the expected time of the next
    call; over a window, so that one call does not decide alone unless it is several times
    slower). Now and then it tries the other one, so that a change of load is noticed: ``PROBE``
    calls after the choice last changed, then after twice as many calls each time the choice
    holds, up to every ``PROBE_MAX``-th call (a probe of the slower driver cost ~6 % of the quiet
    throughput when it came every 8th call). A probe that beats the current choice is repeated on
    the next call, so that the mean soon reflects the new conditions (with the mean alone, one old
    slow call kept the parallel driver off for all of a quiet 90-call benchmark). The drivers give
    the same results bit for bit (tested), so the choice changes only the time. Batches under
    ``PARALLEL_MIN`` tasks, or ``numba.set_num_threads(1)``, always run serially.
    """

    #: Calls from a change of choice to the first probe of the other driver.
    PROBE = 8

    #: The longest interval between two probes (reached while the choice holds).
    PROBE_MAX = 64

    #: Calls per driver whose mean decides.
    WINDOW = 3

    def __init__(self) -> None:
        self.times: dict[str, deque[float]] = {
            mode: deque(maxlen=self.WINDOW) for mode in ("serial", "parallel")
        }
        self.seen = {"serial": 0, "parallel": 0}
        self.calls = 0
        self.best: str | None = None  # (the first decision counts as a change: no probe at once)
        self.interval = self.PROBE
        self.next_probe = self.PROBE

    @staticmethod
    def eligible(n_tasks: int, threads: int) -> bool:
        """Whether a batch may run in parallel at all (else it is always serial, untimed)."""
        return n_tasks >= PARALLEL_MIN and threads > 1

    def choose(self, n_tasks: int, threads: int) -> str:
        """``"serial"`` or ``"parallel"`` for a batch of ``n_tasks`` with ``threads`` threads."""
        if not self.eligible(n_tasks, threads):
            return "serial"
        self.calls += 1
        for mode in ("parallel", "serial"):  # fill both windows first
            if len(self.times[mode]) < self.WINDOW:
                return mode
        # the mean, the expected time of the next call: next to a busy process parallel calls
        # are bimodal (fast while the other process waits, several times slower when a thread is
        # descheduled), and by the median a lucky window switched to them for calls that then
        # ran at 0.84-0.91x one thread (peers.py, loaded); by its slowest call parallel was
        # never taken on this shared machine's slow days, when two threads still gain 1.1-1.5x
        serial, parallel = (_mean(self.times[m]) for m in ("serial", "parallel"))
        best = "parallel" if parallel <= serial else "serial"
        if best != self.best:  # the choice changed: probe again soon
            self.best, self.interval = best, self.PROBE
            self.next_probe = self.calls + self.PROBE
        if self.calls >= self.next_probe:
            self.next_probe = self.calls + self.interval
            self.interval = min(2 * self.interval, self.PROBE_MAX)
            return "serial" if best == "parallel" else "parallel"
        return best

    def record(self, mode: str, seconds: float, iterations: int) -> None:
        """Add a call's wall time over the iterations it ran to ``mode``'s window (not the
        first call of a mode: it starts the threads)."""
        self.seen[mode] += 1
        if self.seen[mode] <= 1:
            return
        value = seconds / max(int(iterations), 1)
        best = self.best
        if best is not None and mode != best and self.times[best]:
            if value < _mean(self.times[best]):  # a probe that beat the choice: probe again at
                self.next_probe = self.calls + 1  # once, so that a window holding an old slow
                # call is refreshed within WINDOW calls instead of after PROBE_MAX-long gaps
        self.times[mode].append(value)


def _mean(values: deque[float]) -> float:
    """The mean of a short window (``np.mean`` costs ~10 us a call, this ~0.3 us)."""
    return sum(values) / len(values)


#: The thread policy of each entry point (solve_kernel, restarts_kernel).
PACES = {"solve": Pace(), "restarts": Pace()}

#: Guards the policies' state when several Python threads solve at once.
_PACE_LOCK = threading.Lock()

#: The driver every eligible batch runs (``"serial"`` or ``"parallel"``), or None: the policy
#: chooses (:func:`pin_driver`).
_PINNED: list[str | None] = [None]


@contextmanager
def pin_driver(mode: str | None) -> Iterator[None]:
    """Run every batch of at least ``PARALLEL_MIN`` tasks with ``mode``'s driver (``"serial"``
    or ``"parallel"``; None: the thread policy) while the context lasts, in every thread.

    The drivers give the same results bit for bit, so this changes only the time; tests pin
    the parallel driver so that what they check does not depend on the machine's load.
    """
    if mode not in (None, "serial", "parallel"):
        raise ValueError(f"`mode` must be 'serial', 'parallel' or None, got {mode!r}")
    old = _PINNED[0]
    _PINNED[0] = mode
    try:
        yield
    finally:
        _PINNED[0] = old


class _Buffers(threading.local):
    """One Python thread's work buffers by ``(n, m, threads)``, allocated on its first call.

    Per thread, not per process: a parallel driver call releases the GIL while its OpenMP team
    runs, so two Python threads calling :func:`solve_kernel` at once would otherwise share (and
    corrupt) one set of buffers, and a task could be reported converged from another task's
    error. Within one call each OpenMP thread uses its own row (:func:`_work_buffers`).
    (Allocating 17 arrays per call cost ~10 us, a quarter of a single-task solve.)
    """

    def __init__(self) -> None:
        self.sets: dict[tuple[int, int, int, int], tuple[np.ndarray, ...]] = {}


_BUFFERS = _Buffers()


def _work_buffers(robot: Robot, threads: int) -> tuple[np.ndarray, ...]:
    """The calling thread's work buffers of ``threads`` kernel threads, in the order of
    ``WORK``: kernel thread ``k`` uses row ``k * PAD`` of each, so no two threads write to one
    cache line (rows are at least 8 bytes, ``PAD`` rows at least 64 apart; sharing a line made
    two threads slower than one)."""
    n, m, g = int(robot.n), int(robot.m), int(robot.goal_dim)
    key = (n, m, g, threads)
    sets = _BUFFERS.sets
    if key not in sets:
        sets[key] = _allocate(n, m, threads, g)
    return sets[key]


def _allocate(n: int, m: int, threads: int, g: int | None = None) -> tuple[np.ndarray, ...]:
    """Buffers for ``n`` joints, ``m`` task rows and goals of ``g`` entries (default m)."""
    rows = threads * PAD if threads > 1 else 1  # (one thread: row 0 only)
    g = m if g is None else g

    def f(*shape: int) -> np.ndarray:
        return np.zeros((rows, *shape))

    return (
        f(g), f(m, n), f(m), f(n), f(g), f(m, n), f(m), f(m, m), f(m, m), f(m, m), f(m), f(n),
        f(m), np.ones((rows, n), dtype=bool), f(n), f(m, m), f(m, m),
    )  # fmt: skip


def _no_paths(robot: Robot, n_tasks: int) -> tuple[np.ndarray, np.ndarray]:
    """The empty recording (:data:`PATHS` with no rows per task, no memory)."""
    return np.zeros((n_tasks, 0, int(robot.n))), np.zeros((n_tasks, 0, int(robot.goal_dim)))


@contextmanager
def _chunks(size: int = CHUNK) -> Iterator[None]:
    """Hand out the tasks of the parallel loop in chunks of ``size``: task lengths differ by
    10-50x (a converging task takes ~10 iterations, a failing one 30-100), and numba's static
    split of a prange would leave one thread idle while the other finishes the slow half."""
    old = nb.get_parallel_chunksize()
    nb.set_parallel_chunksize(size)
    try:
        yield
    finally:
        nb.set_parallel_chunksize(old)


def _kernel_args(
    robot: Robot, q: np.ndarray, goal: np.ndarray, options: KernelOptions
) -> tuple[tuple, np.ndarray]:
    """The driver arguments ``(fk, par, q, goal, limits, options)`` (contiguous copies)."""
    from ..models.jit import address

    spec = kernel_spec(robot)
    assert AVAILABLE and spec is not None, "no compiled kernel for this robot"
    fkj, par = spec
    q = np.require(q, dtype=np.float64, requirements=["C", "W"])
    # a broadcast goal (one start, many goals) is read-only: the drivers take writable arrays
    goal = np.require(goal, dtype=np.float64, requirements=["C", "W"])
    # the kernel's ``limited`` is the blocking joints; a joint it does not block whose range is
    # wider than a turn wraps (:mod:`.limits`)
    block = blocking(robot)
    block.setflags(write=False)
    limits = (robot.lower, robot.upper, block)
    return (address(fkj), par, q, goal, limits, options), q


def _paced(
    name: str, robot: Robot, n_tasks: int, drivers: tuple, args: tuple, iterations: np.ndarray
) -> None:
    """Run ``drivers`` = (serial, parallel) on ``args`` (plus the work buffers) as the thread
    policy ``PACES[name]`` chooses, and tell it the time per iteration (the increase of the
    ``iterations`` array in place)."""
    pace, threads = PACES[name], nb.get_num_threads()
    pinned = _PINNED[0]
    if pinned is not None and Pace.eligible(n_tasks, threads):
        mode = pinned
    else:
        with _PACE_LOCK:
            mode = pace.choose(n_tasks, threads)
    before, start = int(iterations.sum()), time.perf_counter()
    if mode == "serial":
        drivers[0](*args, _work_buffers(robot, 1))
    else:
        with _chunks():
            drivers[1](*args, _work_buffers(robot, threads))
    if pinned is None and Pace.eligible(n_tasks, threads):
        with _PACE_LOCK:
            pace.record(mode, time.perf_counter() - start, int(iterations.sum()) - before)


def solve_kernel(
    robot: Robot, q: np.ndarray, goal: np.ndarray, options: KernelOptions, record: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple | None]:
    """Run the compiled solver on ``q (N, n)`` (modified in place) and ``goal (N, m)``.

    Args:
        robot: Kinematics with a compiled kernel.
        q: Start configurations ``(N, n)``.
        goal: Goals ``(N, m)``.
        options: :meth:`Solver.kernel_options`.
        record: Keep the paths.

    Returns:
        ``q``, iterations ``(N,)``, status codes ``(N,)``, final errors ``(N,)`` and, with
        ``record``, the lockstep trajectories ``(q (T + 1, N, n), k(q) (T + 1, N, m))`` of the
        numpy loop (a task that finished repeats its final row), else None.
    """
    args, q = _kernel_args(robot, q, goal, options)
    n_tasks, rows = q.shape[0], options.max_iter + 1
    out = (np.zeros(n_tasks, dtype=np.int64), np.empty(n_tasks, dtype=np.int64), np.empty(n_tasks))
    passes = np.zeros(n_tasks, dtype=np.int64)
    if record:
        paths = (np.zeros((n_tasks, rows, robot.n)), np.zeros((n_tasks, rows, robot.goal_dim)))
    else:
        paths = _no_paths(robot, n_tasks)
    drivers = (_solve_serial, _solve_parallel)
    _paced("solve", robot, n_tasks, drivers, (*args, *out, passes, paths), out[0])
    if not record:
        return (q, *out, None)
    steps = int(passes.max(initial=0)) + 1
    at = np.minimum(np.arange(steps)[:, None], passes[None, :])  # (T + 1, N)
    tasks = np.arange(n_tasks)[None, :]
    return (q, *out, (paths[0][tasks, at], paths[1][tasks, at]))


def restarts_kernel(
    robot: Robot,
    q: np.ndarray,
    goal: np.ndarray,
    options: tuple[KernelOptions, KernelOptions, KernelOptions],
    tries: int,
    key: np.uint64,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve each task from ``q (N, n)`` and, where that attempt did not converge, from up to
    ``tries`` starts of :func:`jacobian_ik.solvers.restarts.draw_starts` (key ``key``), nearest
    first (:func:`jacobian_ik.solvers.restarts.nearest_first`), until one converges, keeping the
    attempt :func:`jacobian_ik.solvers.restarts.keeps` chooses: the numpy engine's first attempt
    followed by :func:`jacobian_ik.solvers.restarts.with_restarts`, task by task in one parallel
    loop (no second pass over the failed tasks, no starts drawn up front).

    Args:
        robot: Kinematics with a compiled kernel.
        q: Start configurations ``(N, n)`` (modified in place).
        goal: Goals ``(N, m)``.
        options: :meth:`Solver.kernel_options` of the first attempt, of the restart attempts
            but the last, and of the last one.
        tries: Restarts per task (0: the first attempt only).
        key: :func:`jacobian_ik.solvers.restarts.start_key` of the seed.

    Returns:
        The kept attempt's ``q``, iterations of all attempts, status codes and errors.
    """
    first, again, last = options
    (fk, par, q, goal, limits, first), q = _kernel_args(robot, q, goal, first)
    n_tasks, threads = q.shape[0], nb.get_num_threads()
    out = (np.zeros(n_tasks, dtype=np.int64), np.empty(n_tasks, dtype=np.int64), np.empty(n_tasks))
    rows, width = (threads * PAD if threads > 1 else 1), max(tries, 1)
    dist, pool = np.empty((rows, width)), np.empty((rows, width, robot.n))  # (per thread)
    args = (np.uint64(key), tries, dist, pool, fk, par, q, goal, limits, first, again, last, *out)
    drivers = (_restarts_serial, _restarts_parallel)
    _paced("restarts", robot, n_tasks, drivers, (*args, _no_paths(robot, n_tasks)), out[0])
    return (q, *out)
