"""Compiled (numba) kernel of :func:`jacobian_ik.solvers.solve`'s damped least-squares path.

The numpy loop in :mod:`.loop` is the reference: this module repeats its algorithm line for line
(Levenberg or Levenberg-Marquardt with error-scaled or fixed damping, the full step
``xi = min(scale, xi*)``, backtracking, joint-limit clipping with the active set, patience, the
same statuses) for a robot's compiled kinematics (:mod:`jacobian_ik.models.compiled`), one task
per loop iteration. The rules (tolerances, halvings, guards) arrive in the option tuple built by
:meth:`SolveOptions.kernel_tuple`, the status codes are :mod:`.rules`'. The tests compare both
engines task by task over the option grid; differences are rounding only (a 2x2/3x3 adjugate
inverse here, LAPACK there).

``solve()`` uses this path automatically (``engine="auto"``) when numba is installed, the robot
has compiled kinematics and the options are ones the kernel supports (:func:`unsupported`);
the restart policy (starts, which attempt is kept) is :mod:`.restarts`', for both engines.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

from ..models import Robot
from ..models.checks import MAX_ABS
from ..models.compiled import AVAILABLE, kernel_spec, nb
from .restarts import keeps_compiled
from .rules import CONVERGED, LIMIT, MAX_ITER, SINGULAR, STALLED

if TYPE_CHECKING:
    from .options import SolveOptions

__all__ = [
    "AVAILABLE",
    "KERNEL_METHODS",
    "PACES",
    "Pace",
    "kernel_spec",
    "restart_kernel",
    "solve_kernel",
    "unsupported",
]

#: Methods the kernel runs (both have the constant full-step scale 1 of :meth:`Method.scale`).
KERNEL_METHODS = ("levenberg", "lm")

#: Tasks per chunk handed to a thread by the parallel loop.
CHUNK = 4

#: Tasks below this count run serially (thread start-up costs more than it saves).
PARALLEL_MIN = 64

#: Rows between two threads' work buffers (:func:`_work_buffers`): 64 bytes at least.
PAD = 64


def unsupported(opts: SolveOptions) -> list[str]:
    """The options given in ``opts`` that the kernel does not support (empty if none)."""
    found = []
    if opts.method not in KERNEL_METHODS:
        found.append(f"method={opts.method!r}")
    if opts.step is not None:
        found.append(f"step={opts.step!r}")
    if opts.fallback is not None:
        found.append(f"fallback={opts.fallback!r}")
    if opts.record:
        found.append("record=True")
    return found


if nb is not None:
    from numba import types

    from ..models.compiled import FKJ_ADDRESS, as_fkj

    _F = types.float64
    _RO_VECTOR = types.Array(_F, 1, "C", readonly=True)

    #: Numba type of the joint limits ``(lower, upper, limited)``.
    LIMITS = types.Tuple(
        (_RO_VECTOR, _RO_VECTOR, types.Array(types.boolean, 1, "C", readonly=True))
    )

    #: Numba type of :meth:`SolveOptions.kernel_tuple`; its last five items are
    #: ``rules.KERNEL_RULES`` ``(lock_atol, at_limit_atol, halvings, tiny, stall_rtol,
    #: lock_push_rtol)``. (Flat:
    #: a parallel loop cannot take a nested tuple.)
    OPTIONS = types.Tuple(
        (
            *(_F, types.int64, types.int64, types.boolean, _F),
            *(types.boolean, types.boolean, types.boolean, _F),
            *(_F, _F, types.int64, _F, _F, _F),
        )
    )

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
    def _gram(J, cols, M):
        """M = J J^T over the columns ``cols``."""
        m, n = J.shape
        for i in range(m):
            for k in range(i, m):
                s = 0.0
                for j in range(n):
                    if cols[j]:
                        s += J[i, j] * J[k, j]
                M[i, k] = s
                M[k, i] = s

    @nb.njit(cache=True, inline="always")
    def _inverse3(A, B):
        """B = A^-1 (symmetric 3x3, adjugate); False unless det > 0."""
        a0, a1, a2 = A[0, 0], A[0, 1], A[0, 2]
        a4, a5, a8 = A[1, 1], A[1, 2], A[2, 2]
        c0 = a4 * a8 - a5 * a5
        c1 = a2 * a5 - a1 * a8
        c2 = a1 * a5 - a2 * a4
        det = a0 * c0 + a1 * c1 + a2 * c2
        if not det > 0.0:
            return False
        inv = 1.0 / det
        B[0, 0] = c0 * inv
        B[0, 1] = B[1, 0] = c1 * inv
        B[0, 2] = B[2, 0] = c2 * inv
        B[1, 1] = (a0 * a8 - a2 * a2) * inv
        B[1, 2] = B[2, 1] = (a1 * a2 - a0 * a5) * inv
        B[2, 2] = (a0 * a4 - a1 * a1) * inv
        return True

    @nb.njit(cache=True, inline="always")
    def _inverse2(A, B):
        """B = A^-1 (2x2, adjugate); False unless det > 0."""
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        if not det > 0.0:
            return False
        inv = 1.0 / det
        B[0, 0] = A[1, 1] * inv
        B[1, 1] = A[0, 0] * inv
        B[0, 1] = -A[0, 1] * inv
        B[1, 0] = -A[1, 0] * inv
        return True

    @nb.njit(cache=True, inline="always")
    def _pivot(A, B, c):
        """Swap the row with the largest ``|A[r, c]|`` (r >= c) into row c; returns
        (pivot magnitude, -1 if rows were swapped else 1)."""
        m = A.shape[0]
        piv = c
        big = abs(A[c, c])
        for r in range(c + 1, m):
            if abs(A[r, c]) > big:
                big = abs(A[r, c])
                piv = r
        if piv == c or big == 0.0:
            return big, 1.0
        for k in range(m):
            A[c, k], A[piv, k] = A[piv, k], A[c, k]
            B[c, k], B[piv, k] = B[piv, k], B[c, k]
        return big, -1.0

    @nb.njit(cache=True, inline="always")
    def _gauss_jordan(A, B):
        """B = A^-1 by Gauss-Jordan with partial pivoting (A destroyed); False unless det > 0."""
        m = A.shape[0]
        for i in range(m):
            for k in range(m):
                B[i, k] = 1.0 if i == k else 0.0
        det = 1.0
        for c in range(m):
            big, sign = _pivot(A, B, c)
            if big == 0.0:
                return False
            pv = A[c, c]
            det *= sign * pv
            for k in range(m):
                A[c, k] /= pv
                B[c, k] /= pv
            for r in range(m):
                f = A[r, c]
                if r != c and f != 0.0:
                    for k in range(m):
                        A[r, k] -= f * A[c, k]
                        B[r, k] -= f * B[c, k]
        return det > 0.0

    @nb.njit(cache=True, inline="always")
    def _fill(M):
        """The mean of the nonzero diagonal entries of M (the numpy engine's fill of the rows a
        lock leaves without joints)."""
        tr, free = 0.0, 0
        for i in range(M.shape[0]):
            tr += M[i, i]
            free += M[i, i] != 0.0
        return tr / max(free, 1)

    @nb.njit(cache=True, inline="always")
    def _direction(J, e, lam, lm, cols, M, A, B, be, d, u, drop):
        """d = J^T B e, u = M B e with B = (M + lam A)^-1 over the columns ``cols``; ok flag.

        ``M``, ``A``, ``B`` (m, m), ``be`` (m,) are work buffers (no allocation per call; arrays,
        not a tuple of them, which would cost reference counting per call). A is I (Levenberg)
        or diag(M) (``lm``). ``ok`` is ``det > 0`` and a finite ``B e``, as the numpy mask.
        With ``drop`` (after locking), a zero row of J over ``cols`` is dropped: the mean of the
        other diagonal entries on its diagonal, which neither d nor u sees (as
        :func:`.direction._without_zero_rows`).
        """
        m, n = J.shape
        _gram(J, cols, M)
        fill = _fill(M) if drop else 0.0
        for i in range(m):
            for k in range(m):
                A[i, k] = M[i, k]
            mii = fill if drop and M[i, i] == 0.0 else M[i, i]
            A[i, i] = mii + lam * (mii if lm else 1.0)
        if m == 3:
            ok = _inverse3(A, B)
        elif m == 2:
            ok = _inverse2(A, B)
        else:
            ok = _gauss_jordan(A, B)
        if not ok:
            return False
        for i in range(m):
            s = 0.0
            for k in range(m):
                s += B[i, k] * e[k]
            if not np.isfinite(s):
                return False
            be[i] = s
        for j in range(n):
            s = 0.0
            if cols[j]:
                for i in range(m):
                    s += J[i, j] * be[i]
            d[j] = s
        for i in range(m):
            s = 0.0
            for k in range(m):
                s += M[i, k] * be[k]
            u[i] = s
        return True

    @nb.njit(cache=True, inline="always")
    def _lock(q, d, lower, upper, limited, atol, push_rtol, cols):
        """Active set: unset ``cols[j]`` for each limited joint within ``atol`` of a bound that
        d pushes further out (by more than ``push_rtol`` of the largest ``|d_j|``: a push at
        rounding level is no push); True if any was."""
        blocked = False
        push = 0.0
        for j in range(q.shape[0]):
            push = max(push, abs(d[j]))
        push *= push_rtol
        for j in range(q.shape[0]):
            if limited[j] and (
                (q[j] <= lower[j] + atol and d[j] < -push)
                or (q[j] >= upper[j] - atol and d[j] > push)
            ):
                cols[j] = False
                blocked = True
        return blocked

    @nb.njit(cache=True, inline="always")
    def _norm_err(goal, x, e):
        s = 0.0
        for i in range(x.shape[0]):
            e[i] = goal[i] - x[i]
            s += e[i] * e[i]
        return np.sqrt(s)

    @nb.njit(cache=True, inline="always")
    def _trial(fkj, par, q, d, xi, lower, upper, limited, joint_limits, qn, xn, Jn, goal, en):
        """The point ``q + xi d`` (clipped) into ``qn``, its k, J, e; returns its error. A point
        with a joint beyond ``MAX_ABS`` is replaced by ``q`` (the step is not taken)."""
        wild = False
        for j in range(q.shape[0]):
            v = q[j] + xi * d[j]
            if joint_limits and limited[j]:
                v = min(max(v, lower[j]), upper[j])
            qn[j] = v
            wild = wild or not abs(v) <= MAX_ABS
        if wild:
            for j in range(q.shape[0]):
                qn[j] = q[j]
        fkj(par, qn, xn, Jn)
        return _norm_err(goal, xn, en)

    @nb.njit(cache=True, inline="always")
    def _full_step(e, u, scale, tiny):
        """``xi = min(scale, xi*)`` with ``xi* = <e, u> / |u|^2`` (0 where the method ascends)."""
        eu = 0.0
        uu = 0.0
        for i in range(e.shape[0]):
            eu += e[i] * u[i]
            uu += u[i] * u[i]
        return min(scale, eu / uu) if (eu > 0.0 and uu > tiny) else 0.0

    @nb.njit(cache=True, inline="always")
    def _accept(q, x, e, J, qn, xn, en, Jn):
        """Copy the trial point into the current one."""
        m, n = J.shape
        for j in range(n):
            q[j] = qn[j]
        for i in range(m):
            x[i] = xn[i]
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
    def _solve_one(fkj, par, q, goal, limits, options, work):
        """Solve one task in place (q); returns (iterations, status, error).

        ``limits`` is :data:`LIMITS`, ``options`` :data:`OPTIONS`, ``work`` one thread's
        buffers (:func:`_work_buffers`; nothing is allocated per task).
        """
        lower, upper, limited = limits
        tol, max_iter, patience, adaptive, damping, lm, joint_limits, backtrack = options[:8]
        scale, lock_atol, at_limit_atol, halvings, tiny, stall_rtol, push_rtol = options[8:]
        x, J, e, qn, xn, Jn, en, M, A, B, be, d, u, cols, _ = work
        fkj(par, q, x, J)
        err = _norm_err(goal, x, e)
        if err <= tol:
            return 0, CONVERGED, err
        iterations, best, since, status = 0, err, 0, MAX_ITER
        for _ in range(max_iter):
            lam = max(0.5 * err * err, tiny) if adaptive else damping
            cols[:] = True
            ok = _direction(J, e, lam, lm, cols, M, A, B, be, d, u, False)
            if joint_limits and _lock(q, d, lower, upper, limited, lock_atol, push_rtol, cols):
                ok_b = _direction(J, e, lam, lm, cols, M, A, B, be, d, u, True)
                if ok and not ok_b:  # B defined before locking but not after: past a limit
                    status = LIMIT
                ok = ok_b
            if not ok:
                return iterations, (LIMIT if status == LIMIT else SINGULAR), err
            xi = _full_step(e, u, scale, tiny)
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
            improved = err < best * (1.0 - stall_rtol)
            best = err if improved else best
            since = 0 if improved else since + 1
            if err <= tol:
                return iterations, CONVERGED, err
            if not moved or since >= patience:
                if not joint_limits:
                    return iterations, STALLED, err
                return iterations, _stuck_status(q, lower, upper, limited, at_limit_atol), err
        return iterations, status, err

    #: Numba type of one thread's buffers (:func:`_work_buffers`), a leading thread axis.
    WORK = types.Tuple(
        (
            *(_F[:, ::1], _F[:, :, ::1], _F[:, ::1], _F[:, ::1], _F[:, ::1], _F[:, :, ::1]),
            *(_F[:, ::1], _F[:, :, ::1], _F[:, :, ::1], _F[:, :, ::1], _F[:, ::1], _F[:, ::1]),
            *(_F[:, ::1], types.boolean[:, ::1], _F[:, ::1]),
        )
    )

    @nb.njit(cache=True, inline="always")
    def _thread_work(work, k):
        """Thread ``k``'s buffers (row ``k * PAD`` of every array of ``work``)."""
        x, J, e, qn, xn, Jn, en, M, A, B, be, d, u, cols, qt = work
        k = k * PAD
        return (
            x[k], J[k], e[k], qn[k], xn[k], Jn[k], en[k], M[k], A[k], B[k], be[k], d[k], u[k],
            cols[k], qt[k],
        )  # fmt: skip

    # The drivers run without numba's reference counting (``_nrt=False``): with it, every
    # array value bound inside the iteration loop (row views, the buffers, the limits) costs a
    # call into numba's runtime, several times the arithmetic of a small arm's iteration
    # (measured on the selector's kernel: 1.38 -> 0.35 us per PUMA step). Nothing in them may
    # allocate, hence the per-thread buffers.
    @nb.njit((*_DRIVER, WORK), cache=True, _nrt=False)
    def _solve_serial(fk_address, par, q, goal, limits, options, it, st, er, work):
        fkj = as_fkj(fk_address)
        w = _thread_work(work, 0)
        for t in range(q.shape[0]):
            it[t], st[t], er[t] = _solve_one(fkj, par, q[t], goal[t], limits, options, w)

    @nb.njit((*_DRIVER, WORK), cache=True, parallel=True, _nrt=False)
    def _solve_parallel(fk_address, par, q, goal, limits, options, it, st, er, work):
        fkj = as_fkj(fk_address)
        for t in nb.prange(q.shape[0]):
            w = _thread_work(work, nb.get_thread_id())
            it[t], st[t], er[t] = _solve_one(fkj, par, q[t], goal[t], limits, options, w)

    @nb.njit(cache=True, inline="always")
    def _restart_task(t, starts, fkj, par, q, goal, limits, options, it, st, er, w):
        """Task t from ``starts[t, 0]``, ``starts[t, 1]``, ... until one converges; ``q``,
        ``it``, ``st``, ``er`` hold the kept attempt (in: the first one's) and :func:`keeps`
        chooses (:mod:`.restarts`)."""
        n = q.shape[1]
        qt = w[14]
        for r in range(starts.shape[1]):
            for j in range(n):
                qt[j] = starts[t, r, j]
            i, s, e = _solve_one(fkj, par, qt, goal[t], limits, options, w)
            it[t] += i
            if keeps_compiled(s, e, er[t]):
                for j in range(n):
                    q[t, j] = qt[j]
                st[t], er[t] = s, e
            if s == CONVERGED:
                break

    @nb.njit((_F[:, :, ::1], *_DRIVER, WORK), cache=True, _nrt=False)
    def _restarts_serial(starts, fk_address, par, q, goal, limits, options, it, st, er, work):
        fkj = as_fkj(fk_address)
        w = _thread_work(work, 0)
        for t in range(starts.shape[0]):
            _restart_task(t, starts, fkj, par, q, goal, limits, options, it, st, er, w)

    @nb.njit((_F[:, :, ::1], *_DRIVER, WORK), cache=True, parallel=True, _nrt=False)
    def _restarts_parallel(starts, fk_address, par, q, goal, limits, options, it, st, er, work):
        fkj = as_fkj(fk_address)
        for t in nb.prange(starts.shape[0]):
            w = _thread_work(work, nb.get_thread_id())
            _restart_task(t, starts, fkj, par, q, goal, limits, options, it, st, er, w)


class Pace:
    """Which driver, serial or parallel, is faster on this machine now (the thread policy).

    Two threads on two cores halve a batch's time on a quiet machine, but next to another
    CPU-bound process a parallel call waits for whichever thread the OS has descheduled (a
    time slice is milliseconds, as long as a whole call), and two threads ran at about half the
    speed of one. So each kind of call keeps the seconds per iteration of its last ``WINDOW``
    serial and parallel calls and takes the driver with the lower median; every ``PROBE``-th
    call tries the other one, so that a change of load is noticed (a median, so one noisy call
    does not decide). The drivers give the same results bit for bit (tested), so the choice
    changes only the time. Batches under ``PARALLEL_MIN`` tasks, or
    ``numba.set_num_threads(1)``, always run serially.
    """

    #: Every PROBE-th eligible call runs the driver that is not the current choice.
    PROBE = 8

    #: Calls per driver whose median decides.
    WINDOW = 3

    def __init__(self) -> None:
        self.times: dict[str, deque[float]] = {
            mode: deque(maxlen=self.WINDOW) for mode in ("serial", "parallel")
        }
        self.seen = {"serial": 0, "parallel": 0}
        self.calls = 0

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
        serial, parallel = (float(np.median(self.times[m])) for m in ("serial", "parallel"))
        best = "parallel" if parallel <= serial else "serial"
        if self.calls % self.PROBE == 0:
            return "serial" if best == "parallel" else "parallel"
        return best

    def record(self, mode: str, seconds: float, iterations: int) -> None:
        """Add a call's wall time over the iterations it ran to ``mode``'s window (not the
        first call of a mode: it starts the threads)."""
        self.seen[mode] += 1
        if self.seen[mode] > 1:
            self.times[mode].append(seconds / max(int(iterations), 1))


#: The thread policy of each entry point (solve_kernel, restart_kernel).
PACES = {"solve": Pace(), "restarts": Pace()}


def _work_buffers(robot: Robot, threads: int) -> tuple[np.ndarray, ...]:
    """Work buffers of ``threads`` threads, in the order of ``WORK``: thread ``k`` uses row
    ``k * PAD`` of each, so no two threads write to one cache line (rows are at least 8 bytes,
    ``PAD`` rows at least 64 apart; sharing a line made two threads slower than one)."""
    n, m = int(robot.n), int(robot.m)
    rows = threads * PAD if threads > 1 else 1  # (one thread: row 0 only)

    def f(*shape: int) -> np.ndarray:
        return np.zeros((rows, *shape))

    return (
        f(m), f(m, n), f(m), f(n), f(m), f(m, n), f(m), f(m, m), f(m, m), f(m, m), f(m), f(n),
        f(m), np.ones((rows, n), dtype=bool), f(n),
    )  # fmt: skip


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
    robot: Robot, q: np.ndarray, goal: np.ndarray, options: tuple
) -> tuple[tuple, np.ndarray]:
    """The driver arguments ``(fk, par, q, goal, limits, options)`` (contiguous copies)."""
    from ..models.compiled import address

    spec = kernel_spec(robot)
    assert AVAILABLE and spec is not None, "no compiled kernel for this robot"
    fkj, par = spec
    q = np.ascontiguousarray(q, dtype=float)
    goal = np.ascontiguousarray(goal, dtype=float)
    limits = (robot.lower, robot.upper, robot.limited)
    return (address(fkj), par, q, goal, limits, options), q


def _paced(
    name: str, robot: Robot, n_tasks: int, drivers: tuple, args: tuple, iterations: np.ndarray
) -> None:
    """Run ``drivers`` = (serial, parallel) on ``args`` (plus the work buffers) as the thread
    policy ``PACES[name]`` chooses, and tell it the time per iteration (the increase of the
    ``iterations`` array in place)."""
    pace, threads = PACES[name], nb.get_num_threads()
    mode = pace.choose(n_tasks, threads)
    before, start = int(iterations.sum()), time.perf_counter()
    if mode == "serial":
        drivers[0](*args, _work_buffers(robot, 1))
    else:
        with _chunks():
            drivers[1](*args, _work_buffers(robot, threads))
    if Pace.eligible(n_tasks, threads):
        pace.record(mode, time.perf_counter() - start, int(iterations.sum()) - before)


def solve_kernel(
    robot: Robot, q: np.ndarray, goal: np.ndarray, options: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the compiled solver on ``q (N, n)`` (modified in place) and ``goal (N, m)``.

    Args:
        robot: Kinematics with a compiled kernel.
        q: Start configurations ``(N, n)``.
        goal: Goals ``(N, m)``.
        options: :meth:`SolveOptions.kernel_tuple`.

    Returns:
        ``q``, iterations ``(N,)``, status codes ``(N,)`` and final errors ``(N,)``.
    """
    args, q = _kernel_args(robot, q, goal, options)
    n_tasks = q.shape[0]
    out = (np.zeros(n_tasks, dtype=np.int64), np.empty(n_tasks, dtype=np.int64), np.empty(n_tasks))
    _paced("solve", robot, n_tasks, (_solve_serial, _solve_parallel), (*args, *out), out[0])
    return (q, *out)


def restart_kernel(
    robot: Robot,
    starts: np.ndarray,
    goal: np.ndarray,
    options: tuple,
    kept: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run task ``t``'s attempts from ``starts[t, 0]``, ``starts[t, 1]``, ... until one
    converges, keeping the attempt :func:`jacobian_ik.solvers.restarts.keeps` chooses.

    Args:
        robot: Kinematics with a compiled kernel.
        starts: Start configurations ``(N, R, n)``.
        goal: Goals ``(N, m)``.
        options: :meth:`SolveOptions.kernel_tuple`.
        kept: The attempt kept so far ``(q (N, n), iterations, status codes, errors)``.

    Returns:
        The kept attempt's ``q``, iterations of all attempts, status codes and errors.
    """
    args, q = _kernel_args(robot, kept[0], goal, options)
    it, st = (np.array(a, dtype=np.int64) for a in kept[1:3])
    er = np.array(kept[3], dtype=float)
    starts = np.ascontiguousarray(starts, dtype=float)
    drivers = (_restarts_serial, _restarts_parallel)
    _paced("restarts", robot, starts.shape[0], drivers, (starts, *args, it, st, er), it)
    return q, it, st, er
