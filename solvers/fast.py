"""Compiled (numba) kernels of :func:`jacobian_ik.solvers.solve`'s damped least-squares path.

The numpy implementation in :mod:`.solve` is the reference: this module repeats its algorithm
line for line (Levenberg or Levenberg-Marquardt with error-scaled or fixed damping, the full step
``xi = min(1, xi*)``, backtracking, joint-limit clipping with the active set, patience, the same
statuses) for the analytic kinematics of the four robots, one task per loop iteration. The tests
compare both paths task by task. Differences are rounding only (a 2x2/3x3 Gauss-Jordan inverse
here, LAPACK there).

``solve()`` uses this path automatically (``engine="auto"``) when numba is installed, the robot
uses the analytic backend and the options are the default kind (``levenberg``/``lm``, full
step, no fallback, no recording); ``engine="numpy"`` forces the reference.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from ..models import Robot
from ..models.compiled import AVAILABLE, kernel_spec, nb

if nb is not None:
    from ..models.compiled import fkj

__all__ = [
    "AVAILABLE",
    "STALL_RTOL",
    "kernel_options",
    "kernel_spec",
    "restart_kernel",
    "solve_kernel",
]

#: Status codes of the kernel, in the order of :data:`jacobian_ik.solvers.solve.STATUSES`.
CONVERGED, MAX_ITER, STALLED, SINGULAR, LIMIT = 0, 1, 2, 3, 4

#: Progress that counts for ``patience``: the error must shrink by this fraction (1 %); the numpy
#: path (``solve.STALL_RTOL``) uses the same constant. (A task creeping along a joint limit
#: improves by ~1e-4 % per iteration for hundreds of iterations without ever converging.)
STALL_RTOL = 1e-2

#: Tasks per chunk handed to a thread by the parallel loops.
CHUNK = 4

#: Tasks below this count run serially (thread start-up costs more than it saves).
PARALLEL_MIN = 64


if nb is not None:

    @nb.njit(cache=True)
    def _direction(J, e, lam, lm, cols, M, A, B, be, d, u):
        """d = J^T B e, u = M B e with B = (M + lam A)^-1 over the columns ``cols``; ok flag.

        ``M``, ``A``, ``B`` (m, m), ``be`` (m,) are work buffers (no allocation per call). The
        inverse is the adjugate formula for m = 2, 3 and Gauss-Jordan otherwise; ``ok`` is
        ``det > 0`` and a finite ``B e``, as the numpy path's mask.
        """
        m, n = J.shape
        for i in range(m):
            for k in range(i, m):
                s = 0.0
                for j in range(n):
                    if cols[j]:
                        s += J[i, j] * J[k, j]
                M[i, k] = s
                M[k, i] = s
        for i in range(m):
            for k in range(m):
                A[i, k] = M[i, k]
            A[i, i] += lam * (M[i, i] if lm else 1.0)
        if m == 3:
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
        elif m == 2:
            det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
            if not det > 0.0:
                return False
            inv = 1.0 / det
            B[0, 0] = A[1, 1] * inv
            B[1, 1] = A[0, 0] * inv
            B[0, 1] = -A[0, 1] * inv
            B[1, 0] = -A[1, 0] * inv
        else:  # Gauss-Jordan with partial pivoting on A (destroyed)
            for i in range(m):
                for k in range(m):
                    B[i, k] = 1.0 if i == k else 0.0
            det = 1.0
            for c in range(m):
                piv = c
                big = abs(A[c, c])
                for r in range(c + 1, m):
                    if abs(A[r, c]) > big:
                        big = abs(A[r, c])
                        piv = r
                if big == 0.0:
                    return False
                if piv != c:
                    det = -det
                    for k in range(m):
                        A[c, k], A[piv, k] = A[piv, k], A[c, k]
                        B[c, k], B[piv, k] = B[piv, k], B[c, k]
                pv = A[c, c]
                det *= pv
                for k in range(m):
                    A[c, k] /= pv
                    B[c, k] /= pv
                for r in range(m):
                    if r != c:
                        f = A[r, c]
                        if f != 0.0:
                            for k in range(m):
                                A[r, k] -= f * A[c, k]
                                B[r, k] -= f * B[c, k]
            if not det > 0.0:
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

    @nb.njit(cache=True)
    def _norm_err(goal, x, e):
        s = 0.0
        for i in range(x.shape[0]):
            e[i] = goal[i] - x[i]
            s += e[i] * e[i]
        return np.sqrt(s)

    @nb.njit(cache=True)
    def _trial(kind, par, q, d, xi, lower, upper, limited, joint_limits, qn, xn, Jn, goal, en):
        for j in range(q.shape[0]):
            v = q[j] + xi * d[j]
            if joint_limits and limited[j]:
                v = min(max(v, lower[j]), upper[j])
            qn[j] = v
        fkj(kind, par, qn, xn, Jn)
        return _norm_err(goal, xn, en)

    @nb.njit(cache=True)
    def _solve_one(kind, par, q, goal, limits, options):
        """Solve one task in place (q); returns (iterations, status, error).

        ``limits`` is ``(lower, upper, limited)``, ``options`` is ``(tol, max_iter, patience,
        adaptive, damping, lm, joint_limits, backtrack)`` (see :func:`kernel_options`).
        """
        lower, upper, limited = limits
        tol, max_iter, patience, adaptive, damping, lm, joint_limits, backtrack = options
        n = q.shape[0]
        m = goal.shape[0]
        x = np.empty(m)
        J = np.empty((m, n))
        e = np.empty(m)
        xn = np.empty(m)
        Jn = np.empty((m, n))
        en = np.empty(m)
        qn = np.empty(n)
        Mw = np.empty((m, m))
        A = np.empty((m, m))
        B = np.empty((m, m))
        be = np.empty(m)
        d = np.empty(n)
        u = np.empty(m)
        cols = np.ones(n, dtype=np.bool_)
        fkj(kind, par, q, x, J)
        err = _norm_err(goal, x, e)
        if err <= tol:
            return 0, CONVERGED, err
        iterations = 0
        best = err
        since = 0
        status = MAX_ITER
        for _ in range(max_iter):
            lam = max(0.5 * err * err, 1e-300) if adaptive else damping
            for j in range(n):
                cols[j] = True
            ok = _direction(J, e, lam, lm, cols, Mw, A, B, be, d, u)
            if joint_limits:
                blocked = False
                for j in range(n):
                    if limited[j] and (
                        (q[j] <= lower[j] + 1e-12 and d[j] < 0.0)
                        or (q[j] >= upper[j] - 1e-12 and d[j] > 0.0)
                    ):
                        cols[j] = False
                        blocked = True
                if blocked:
                    ok_b = _direction(J, e, lam, lm, cols, Mw, A, B, be, d, u)
                    if ok and not ok_b:
                        status = LIMIT
                    ok = ok_b
            if not ok:
                if status != LIMIT:
                    status = SINGULAR
                return iterations, status, err
            eu = 0.0
            uu = 0.0
            for i in range(m):
                eu += e[i] * u[i]
                uu += u[i] * u[i]
            xi = min(1.0, eu / uu) if (eu > 0.0 and uu > 1e-300) else 0.0
            err_new = _trial(
                kind, par, q, d, xi, lower, upper, limited, joint_limits, qn, xn, Jn, goal, en
            )
            if backtrack:
                for _h in range(10):
                    if not (err_new > err and xi > 0.0):
                        break
                    xi *= 0.5
                    err_new = _trial(
                        kind,
                        par,
                        q,
                        d,
                        xi,
                        lower,
                        upper,
                        limited,
                        joint_limits,
                        qn,
                        xn,
                        Jn,
                        goal,
                        en,
                    )
                if err_new > err:
                    xi = 0.0
            moving = xi > 0.0
            if moving:
                for j in range(n):
                    q[j] = qn[j]
                for i in range(m):
                    x[i] = xn[i]
                    e[i] = en[i]
                    for j in range(n):
                        J[i, j] = Jn[i, j]
                err = err_new
                iterations += 1
            improved = err < best * (1.0 - STALL_RTOL)
            if improved:
                best = err
            since = 0 if improved else since + 1
            if err <= tol:
                return iterations, CONVERGED, err
            if not moving or since >= patience:
                at_limit = False
                for j in range(n):
                    if limited[j] and (q[j] <= lower[j] + 1e-9 or q[j] >= upper[j] - 1e-9):
                        at_limit = True
                return iterations, (LIMIT if at_limit else STALLED), err
        return iterations, status, err

    @nb.njit(cache=True)
    def _solve_serial(kind, par, q, goal, limits, options, it, st, er):
        for t in range(q.shape[0]):
            it[t], st[t], er[t] = _solve_one(kind, par, q[t], goal[t], limits, options)

    @nb.njit(cache=True, parallel=True)
    def _solve_parallel(kind, par, q, goal, limits, options, it, st, er):
        for t in nb.prange(q.shape[0]):
            it[t], st[t], er[t] = _solve_one(kind, par, q[t], goal[t], limits, options)

    @nb.njit(cache=True, parallel=True)
    def _restarts(kind, par, starts, goal, limits, options, q_out, it, st, er):
        for t in nb.prange(starts.shape[0]):
            total = 0
            best = np.inf
            for r in range(starts.shape[1]):
                qt = starts[t, r].copy()
                i, s, e = _solve_one(kind, par, qt, goal[t], limits, options)
                total += i
                if s == CONVERGED or e < best:
                    best = e
                    q_out[t] = qt
                    st[t] = s
                    er[t] = e
                if s == CONVERGED:
                    break
            it[t] = total


@contextmanager
def _chunks(size: int = CHUNK) -> Iterator[None]:
    """Hand out the tasks of the parallel loops in chunks of ``size``: task lengths differ by
    10-50x (a converging task takes ~10 iterations, a failing one 30-100), and numba's static
    split of a prange would leave one thread idle while the other finishes the slow half."""
    old = nb.get_parallel_chunksize()
    nb.set_parallel_chunksize(size)
    try:
        yield
    finally:
        nb.set_parallel_chunksize(old)


def kernel_options(
    *,
    tol: float,
    max_iter: int,
    patience: int,
    adaptive: bool,
    damping: float,
    lm: bool,
    joint_limits: bool,
    backtrack: bool,
) -> tuple[float, int, int, bool, float, bool, bool, bool]:
    """The kernels' option tuple (typed once, so numba compiles one signature)."""
    return (
        float(tol),
        int(max_iter),
        int(patience),
        bool(adaptive),
        float(damping),
        bool(lm),
        bool(joint_limits),
        bool(backtrack),
    )


def _spec_and_limits(robot: Robot) -> tuple[int, np.ndarray, tuple[np.ndarray, ...]]:
    spec = kernel_spec(robot)
    assert AVAILABLE and spec is not None, "no compiled kernel for this robot"
    return spec[0], spec[1], (robot.lower, robot.upper, robot.limited)


def restart_kernel(
    robot: Robot, starts: np.ndarray, goal: np.ndarray, options: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve task ``t`` from ``starts[t, 0]``, ``starts[t, 1]``, ... until one converges.

    Args:
        robot: Kinematics with a compiled kernel.
        starts: Start configurations ``(N, R, n)``.
        goal: Goals ``(N, m)``.
        options: :func:`kernel_options`.

    Returns:
        The kept attempt's ``q``, the iterations of all attempts, its status code and error.
    """
    kind, par, limits = _spec_and_limits(robot)
    n_tasks = starts.shape[0]
    q_out = np.zeros((n_tasks, robot.n))
    it = np.zeros(n_tasks, dtype=np.int64)
    st = np.zeros(n_tasks, dtype=np.int64)
    er = np.zeros(n_tasks)
    starts = np.ascontiguousarray(starts, dtype=float)
    goal = np.ascontiguousarray(goal, dtype=float)
    with _chunks():
        _restarts(kind, par, starts, goal, limits, options, q_out, it, st, er)
    return q_out, it, st, er


def solve_kernel(
    robot: Robot, q: np.ndarray, goal: np.ndarray, options: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the compiled solver on ``q (N, n)`` (modified in place) and ``goal (N, m)``.

    Args:
        robot: Kinematics with a compiled kernel.
        q: Start configurations ``(N, n)``.
        goal: Goals ``(N, m)``.
        options: :func:`kernel_options`.

    Returns:
        ``q``, iterations ``(N,)``, status codes ``(N,)`` and final errors ``(N,)``.
    """
    kind, par, limits = _spec_and_limits(robot)
    n_tasks = q.shape[0]
    q = np.ascontiguousarray(q, dtype=float)
    goal = np.ascontiguousarray(goal, dtype=float)
    it = np.empty(n_tasks, dtype=np.int64)
    st = np.empty(n_tasks, dtype=np.int64)
    er = np.empty(n_tasks)
    args = (kind, par, q, goal, limits, options, it, st, er)
    if n_tasks < PARALLEL_MIN:
        _solve_serial(*args)
    else:
        with _chunks():
            _solve_parallel(*args)
    return q, it, st, er
