"""Compiled (numba) arithmetic of the paper's methods for the solver kernel (:mod:`.fast`).

:mod:`.methods` is the reference: every method maps ``M = J J^T`` to the ``B`` of eq 16 with the
same definedness masks (a relative determinant test for pinv, positive diagonal entries for mLM,
a positive trace for alpha), and :func:`direction` forms ``d = J^T B e`` and ``u = M B e`` over
the free joints as :func:`jacobian_ik.solvers.limited_direction` does, including its fill of the
task rows a lock leaves without joints. Every sum runs in index order, as the numpy helpers of
:mod:`.direction`; the inverses are the 2x2/3x3 adjugate or Gauss-Jordan (LAPACK in numpy) and
``approx2``'s products plain loops (BLAS in numpy), so those differ in the last bits.

The active set's lock (:func:`lock_columns`) and the step coefficient (:func:`step_xi`) are
here too: the solver's kernel (:mod:`.fast`) and the selector's
(:mod:`jacobian_ik.envs.select.kernel`) call these one set of compiled functions.

Methods are passed by code (their index in :data:`METHOD_CODES`); ``adjoint`` (an eigen-
decomposition) and ``alpha="a5"`` (the largest eigenvalue) are left to numpy.
"""

from __future__ import annotations

import numpy as np

from ..models.jit import nb

__all__ = ["METHOD_CODES", "alpha_spec"]

#: The methods the kernel runs; a method's code is its index here.
METHOD_CODES = ("levenberg", "lm", "pinv", "transpose", "mlm", "approx1", "approx2")
LEVENBERG, LM, PINV, TRANSPOSE, MLM, APPROX1, APPROX2 = range(len(METHOD_CODES))


def alpha_spec(alpha: str | float, m: int) -> tuple[float, bool]:
    """``(value, by_trace)``: alpha is ``value / tr M`` when ``by_trace`` (a1..a4), else
    ``value`` itself (a number). ``"a5"`` has no spec (the kernel does not run it)."""
    from .methods import alpha_numerator

    if isinstance(alpha, str):
        return alpha_numerator(alpha, m), True
    return float(alpha), False


if nb is not None:

    @nb.njit(cache=True, inline="always")
    def _gram_loops(J, cols, M):
        """M = J J^T over the columns ``cols``, for any m."""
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
    def _gram3(J, cols, M):
        """:func:`_gram_loops` at m = 3 with its six sums as independent accumulators (each sum
        in the same order from 0.0, so the same bits; the loops' one dependent chain of adds
        per entry cost ~3x the time)."""
        s00 = s01 = s02 = s11 = s12 = s22 = 0.0
        for j in range(J.shape[1]):
            if cols[j]:
                a0, a1, a2 = J[0, j], J[1, j], J[2, j]
                s00 += a0 * a0
                s01 += a0 * a1
                s02 += a0 * a2
                s11 += a1 * a1
                s12 += a1 * a2
                s22 += a2 * a2
        M[0, 0], M[1, 1], M[2, 2] = s00, s11, s22
        M[0, 1] = M[1, 0] = s01
        M[0, 2] = M[2, 0] = s02
        M[1, 2] = M[2, 1] = s12

    # The m = 6 paths below are compiled once and called, not inlined: inlined into every site
    # that may see a pose, their unrolled bodies cost about 10 s of a cold first run.
    @nb.njit(cache=True, _nrt=False)
    def _gram6(J, cols, M):
        """:func:`_gram_loops` at m = 6 (a pose), 21 independent accumulators, the same bits
        (measured: 150 -> 50 ns for 7 joints)."""
        s00 = s01 = s02 = s03 = s04 = s05 = s11 = s12 = s13 = s14 = s15 = 0.0
        s22 = s23 = s24 = s25 = s33 = s34 = s35 = s44 = s45 = s55 = 0.0
        for j in range(J.shape[1]):
            if cols[j]:
                a0, a1, a2, a3, a4, a5 = J[0, j], J[1, j], J[2, j], J[3, j], J[4, j], J[5, j]
                s00 += a0 * a0
                s01 += a0 * a1
                s02 += a0 * a2
                s03 += a0 * a3
                s04 += a0 * a4
                s05 += a0 * a5
                s11 += a1 * a1
                s12 += a1 * a2
                s13 += a1 * a3
                s14 += a1 * a4
                s15 += a1 * a5
                s22 += a2 * a2
                s23 += a2 * a3
                s24 += a2 * a4
                s25 += a2 * a5
                s33 += a3 * a3
                s34 += a3 * a4
                s35 += a3 * a5
                s44 += a4 * a4
                s45 += a4 * a5
                s55 += a5 * a5
        M[0, 0], M[1, 1], M[2, 2], M[3, 3], M[4, 4], M[5, 5] = s00, s11, s22, s33, s44, s55
        M[0, 1] = M[1, 0] = s01
        M[0, 2] = M[2, 0] = s02
        M[0, 3] = M[3, 0] = s03
        M[0, 4] = M[4, 0] = s04
        M[0, 5] = M[5, 0] = s05
        M[1, 2] = M[2, 1] = s12
        M[1, 3] = M[3, 1] = s13
        M[1, 4] = M[4, 1] = s14
        M[1, 5] = M[5, 1] = s15
        M[2, 3] = M[3, 2] = s23
        M[2, 4] = M[4, 2] = s24
        M[2, 5] = M[5, 2] = s25
        M[3, 4] = M[4, 3] = s34
        M[3, 5] = M[5, 3] = s35
        M[4, 5] = M[5, 4] = s45

    @nb.njit(cache=True, inline="always")
    def gram(J, cols, M):
        """M = J J^T over the columns ``cols`` (each entry summed over j in index order from
        0.0: the numpy reference's order; m = 3 and 6 written out, the same bits)."""
        m = J.shape[0]
        if m == 3:
            _gram3(J, cols, M)
        elif m == 6:
            _gram6(J, cols, M)
        else:
            _gram_loops(J, cols, M)

    @nb.njit(cache=True, inline="always")
    def trace(M):
        s = 0.0
        for i in range(M.shape[0]):
            s += M[i, i]
        return s

    @nb.njit(cache=True, inline="always")
    def _inverse3(A, B):
        """B = A^-1 (symmetric 3x3, adjugate); returns det (B is untouched unless det > 0)."""
        a0, a1, a2 = A[0, 0], A[0, 1], A[0, 2]
        a4, a5, a8 = A[1, 1], A[1, 2], A[2, 2]
        c0 = a4 * a8 - a5 * a5
        c1 = a2 * a5 - a1 * a8
        c2 = a1 * a5 - a2 * a4
        det = a0 * c0 + a1 * c1 + a2 * c2
        if not det > 0.0:
            return det
        inv = 1.0 / det
        B[0, 0] = c0 * inv
        B[0, 1] = B[1, 0] = c1 * inv
        B[0, 2] = B[2, 0] = c2 * inv
        B[1, 1] = (a0 * a8 - a2 * a2) * inv
        B[1, 2] = B[2, 1] = (a1 * a2 - a0 * a5) * inv
        B[2, 2] = (a0 * a4 - a1 * a1) * inv
        return det

    @nb.njit(cache=True, inline="always")
    def _inverse2(A, B):
        """B = A^-1 (2x2, adjugate); returns det (B is untouched unless det > 0)."""
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        if not det > 0.0:
            return det
        inv = 1.0 / det
        B[0, 0] = A[1, 1] * inv
        B[1, 1] = A[0, 0] * inv
        B[0, 1] = -A[0, 1] * inv
        B[1, 0] = -A[1, 0] * inv
        return det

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
        """B = A^-1 by Gauss-Jordan with partial pivoting (A destroyed); returns det."""
        m = A.shape[0]
        for i in range(m):
            for k in range(m):
                B[i, k] = 1.0 if i == k else 0.0
        det = 1.0
        for c in range(m):
            big, sign = _pivot(A, B, c)
            if big == 0.0:
                return 0.0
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
        return det

    @nb.njit(cache=True, inline="always")
    def _inverse(A, B):
        """B = A^-1 (A may be destroyed); returns det (B is meaningful only if det > 0)."""
        m = A.shape[0]
        if m == 3:
            return _inverse3(A, B)
        if m == 2:
            return _inverse2(A, B)
        return _gauss_jordan(A, B)

    @nb.njit(cache=True, inline="always")
    def alpha_of(tr, value, by_trace, tiny_trace):
        """alpha of eq 21 (``value / tr`` or ``value``) and whether it is defined."""
        if not by_trace:
            return value, True
        if tr > tiny_trace:
            return value / tr, True
        return 0.0, False

    @nb.njit(cache=True, inline="always")
    def _eye_minus(B, c, F):
        """B = I - c F."""
        m = F.shape[0]
        for i in range(m):
            for k in range(m):
                B[i, k] = (1.0 if i == k else 0.0) - c * F[i, k]

    @nb.njit(cache=True, inline="always")
    def _product(X, Y, Z):
        """Z = X Y (Z distinct from X and Y)."""
        m = X.shape[0]
        for i in range(m):
            for k in range(m):
                s = 0.0
                for j in range(m):
                    s += X[i, j] * Y[j, k]
                Z[i, k] = s

    @nb.njit(cache=True, inline="always")
    def _second_approx(a, F, A, B, T):
        """B = I + M_a (-3/2 I + M_a (I - M_a / 4)) with M_a = a F (eq 13); A, T scratch."""
        m = F.shape[0]
        for i in range(m):
            for k in range(m):
                A[i, k] = a * F[i, k]  # M_a
        _eye_minus(T, 0.25, A)  # I - M_a / 4
        _product(A, T, B)
        for i in range(m):
            B[i, i] += -1.5  # -3/2 I + M_a (I - M_a / 4)
        _product(A, B, T)
        for i in range(m):
            for k in range(m):
                B[i, k] = (1.0 if i == k else 0.0) + T[i, k]

    @nb.njit(cache=True, inline="always")
    def matrix(code, F, lam, value, by_trace, A, B, T, rtol, tiny_trace):
        """B of method ``code`` for M = F (``lam``: the damping; ``value``, ``by_trace``: alpha,
        :func:`alpha_spec`); True where B is defined (the numpy mask). A, T are scratch."""
        m = F.shape[0]
        tr = trace(F)
        if code == LEVENBERG or code == LM:
            for i in range(m):
                for k in range(m):
                    A[i, k] = F[i, k]
                A[i, i] = F[i, i] + lam * (F[i, i] if code == LM else 1.0)
            return trace(A) > tiny_trace and _inverse(A, B) > 0.0
        if code == PINV:
            for i in range(m):
                for k in range(m):
                    A[i, k] = F[i, k]
            scale = (tr / m) ** m
            return tr > tiny_trace and scale > 0.0 and _inverse(A, B) > rtol * scale
        if code == TRANSPOSE:
            for i in range(m):
                for k in range(m):
                    B[i, k] = 1.0 if i == k else 0.0
            return True
        if code == MLM:
            ok = tr > tiny_trace
            for i in range(m):
                ok = ok and F[i, i] > rtol * tr
            for i in range(m):
                for k in range(m):
                    B[i, k] = (1.0 / F[i, i]) if (ok and i == k) else 0.0
            return ok
        a, ok = alpha_of(tr, value, by_trace, tiny_trace)
        if code == APPROX1:
            _eye_minus(B, 0.5 * a, F)
        else:
            _second_approx(a, F, A, B, T)
        return ok

    @nb.njit(cache=True, inline="always")
    def full_scale(code, M, value, by_trace, tiny_trace):
        """:meth:`Method.scale`: 1 (levenberg, lm, pinv, mlm), 1 / tr M (transpose), 2 alpha
        (approx1) or 4 alpha (approx2); 0 where undefined."""
        tr = trace(M)
        if code == TRANSPOSE:
            return 1.0 / tr if tr > tiny_trace else 0.0
        if code == APPROX1 or code == APPROX2:
            a, _ = alpha_of(tr, value, by_trace, tiny_trace)
            return (2.0 if code == APPROX1 else 4.0) * a
        return 1.0

    @nb.njit(cache=True, inline="always")
    def _fill(M, F):
        """F = M with the zero diagonal entries set to the mean of the others (the numpy
        engine's fill of the task rows a lock leaves without joints); False if none is zero."""
        m = M.shape[0]
        tr, free = 0.0, 0
        for i in range(m):
            tr += M[i, i]
            free += M[i, i] != 0.0
        fill = tr / max(free, 1)
        for i in range(m):
            for k in range(m):
                F[i, k] = M[i, k]
            if M[i, i] == 0.0:
                F[i, i] = fill
        return free < m

    # Called, not inlined (one compiled copy for every kernel): the general path (every
    # method's B, the locked directions) inlined into the solver's kernel took most of a cold
    # first run's compilation (reproduce 73 -> 45 s; the hot paths, dls_direction and
    # chol_direction, stay inlined).
    @nb.njit(cache=True, _nrt=False)
    def direction(J, e, lam, method, cols, locked, work, rules):
        """d = J^T B e and u = M B e over the columns ``cols``; True where B is defined.

        ``method`` is ``(code, alpha value, alpha by_trace)``, ``work`` the buffers ``(M, F, A,
        B, T, be, d, u)`` (M is left as J J^T over ``cols``), ``rules`` ``(rtol, tiny_trace)``.
        After locking (``locked``), where B is undefined only because a task row has no free
        joint, B is formed with that row's diagonal filled (:func:`_fill`), which neither d nor u
        sees (as :func:`jacobian_ik.solvers.direction._without_zero_rows`). ``ok`` also needs a
        finite ``B e``. (One call site of :func:`matrix`, in a loop: each inlined copy of it
        costs the kernel's compilation seconds.)
        """
        code, value, by_trace = method
        M, F, A, B, T, be, d, u = work
        rtol, tiny_trace = rules
        gram(J, cols, M)
        ok = False
        for attempt in range(2):
            if attempt == 1 and not (locked and _fill(M, F)):
                break
            X = M if attempt == 0 else F
            ok = matrix(code, X, lam, value, by_trace, A, B, T, rtol, tiny_trace)
            if ok:
                break
        if not ok:
            return False
        return _motion(J, e, M, B, cols, be, d, u)

    @nb.njit(cache=True, inline="always")
    def _motion(J, e, M, B, cols, be, d, u):
        """B e, d = J^T B e over the columns ``cols`` and u = M B e; False if B e is not
        finite."""
        m = J.shape[0]
        for i in range(m):
            s = 0.0
            for k in range(m):
                s += B[i, k] * e[k]
            if not np.isfinite(s):
                return False
            be[i] = s
        _joint_motion(J, M, cols, be, d, u)
        return True

    @nb.njit(cache=True, inline="always")
    def _joint_motion_loops(J, M, cols, be, d, u, m):
        """:func:`_joint_motion` for ``m`` rows (a literal 6 lets LLVM unroll the row loops)."""
        n = J.shape[1]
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

    @nb.njit(cache=True, _nrt=False)
    def _joint_motion6(J, M, cols, be, d, u):
        """:func:`_joint_motion_loops` at m = 6 (unrolled; compiled once, called)."""
        _joint_motion_loops(J, M, cols, be, d, u, 6)

    @nb.njit(cache=True, inline="always")
    def _joint_motion(J, M, cols, be, d, u):
        """d = J^T be over the columns ``cols`` and u = M be."""
        if J.shape[0] == 6:
            _joint_motion6(J, M, cols, be, d, u)
        else:
            _joint_motion_loops(J, M, cols, be, d, u, J.shape[0])

    @nb.njit(cache=True, inline="always")
    def _cholesky_solve(A, e, be, m):
        """``be`` = (L L^T)^-1 e with A = L L^T factorised in place (L in the lower triangle);
        False where A is not positive definite or the solution not finite. (Called with a
        literal m = 6 for a pose, so LLVM unrolls the loops: the same operations.)"""
        for j in range(m):  # A = L L^T, L in the lower triangle
            s = A[j, j]
            for k in range(j):
                s -= A[j, k] * A[j, k]
            if not s > 0.0:
                return False
            diag = np.sqrt(s)
            A[j, j] = diag
            for i in range(j + 1, m):
                t = A[i, j]
                for k in range(j):
                    t -= A[i, k] * A[j, k]
                A[i, j] = t / diag
        for i in range(m):  # L y = e
            s = e[i]
            for k in range(i):
                s -= A[i, k] * be[k]
            be[i] = s / A[i, i]
        for i in range(m - 1, -1, -1):  # L^T (B e) = y
            s = be[i]
            for k in range(i + 1, m):
                s -= A[k, i] * be[k]
            if not np.isfinite(s / A[i, i]):
                return False
            be[i] = s / A[i, i]
        return True

    @nb.njit(cache=True, _nrt=False)
    def _cholesky_solve6(A, e, be):
        """:func:`_cholesky_solve` at m = 6 (unrolled; compiled once, called)."""
        return _cholesky_solve(A, e, be, 6)

    @nb.njit(cache=True, inline="always")
    def chol_direction(J, e, lam, lm, tiny_trace, cols, work):
        """:func:`direction` of levenberg (``lm`` False) or lm with every joint free, for any m
        (a pose's 6 rows): ``B e`` as the solution of ``(M + lam D) y = e`` by a Cholesky
        factorisation (m^3 / 6 multiplications, against Gauss-Jordan's m^3 for B itself; B is
        never formed, only B e is used). Defined where ``M + lam D`` is positive definite with a
        trace above ``tiny_trace`` (numpy's test, ``det > 0`` of that symmetric matrix, up to
        rounding); True where B e is finite."""
        M, _, A, _, _, be, d, u = work
        m = J.shape[0]
        gram(J, cols, M)
        tr = 0.0
        for i in range(m):
            for k in range(i + 1):
                A[i, k] = M[i, k]
            A[i, i] = M[i, i] + lam * (M[i, i] if lm else 1.0)
            tr += A[i, i]
        if not tr > tiny_trace:
            return False
        solved = _cholesky_solve6(A, e, be) if m == 6 else _cholesky_solve(A, e, be, m)
        if not solved:
            return False
        _joint_motion(J, M, cols, be, d, u)
        return True

    @nb.njit(cache=True, inline="always")
    def dls_direction(J, e, lam, lm, tiny_trace, cols, work):
        """:func:`direction` of levenberg (``lm`` False) or lm with every joint free
        (``cols`` all True), for m = 2 or 3, its matrix written out: the same operations in the
        same order (so the same bits, tested) without the general path's method dispatch and
        m-loops. ``work`` as there; True where B is defined and B e finite."""
        M, _, _, B, _, be, d, u = work
        m = J.shape[0]
        gram(J, cols, M)
        if m == 3:
            a0 = M[0, 0] + lam * (M[0, 0] if lm else 1.0)
            a4 = M[1, 1] + lam * (M[1, 1] if lm else 1.0)
            a8 = M[2, 2] + lam * (M[2, 2] if lm else 1.0)
            a1, a2, a5 = M[0, 1], M[0, 2], M[1, 2]
            trace = 0.0 + a0 + a4 + a8
            c0 = a4 * a8 - a5 * a5
            c1 = a2 * a5 - a1 * a8
            c2 = a1 * a5 - a2 * a4
            det = a0 * c0 + a1 * c1 + a2 * c2
            if not (trace > tiny_trace and det > 0.0):
                return False
            inv = 1.0 / det
            B[0, 0] = c0 * inv
            B[0, 1] = B[1, 0] = c1 * inv
            B[0, 2] = B[2, 0] = c2 * inv
            B[1, 1] = (a0 * a8 - a2 * a2) * inv
            B[1, 2] = B[2, 1] = (a1 * a2 - a0 * a5) * inv
            B[2, 2] = (a0 * a4 - a1 * a1) * inv
        else:
            a0 = M[0, 0] + lam * (M[0, 0] if lm else 1.0)
            a3 = M[1, 1] + lam * (M[1, 1] if lm else 1.0)
            a1 = M[0, 1]
            trace = 0.0 + a0 + a3
            det = a0 * a3 - a1 * a1
            if not (trace > tiny_trace and det > 0.0):
                return False
            inv = 1.0 / det
            B[0, 0] = a3 * inv
            B[1, 1] = a0 * inv
            B[0, 1] = -a1 * inv
            B[1, 0] = -a1 * inv
        return _motion(J, e, M, B, cols, be, d, u)

    @nb.njit(cache=True, inline="always")
    def lock_columns(q, d, lower, upper, limited, atol, push_rtol, cols):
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
    def step_xi(e, d, u, scale, h, joint, tiny):
        """xi of :func:`jacobian_ik.solvers.step_coefficient`: ``min(scale, xi*)`` for the full
        step (``h < 0``), else ``min(h / |v|, xi*)`` with v = d (``joint``) or u; ``xi* =
        <e, u> / |u|^2``, 0 where the method ascends."""
        eu = 0.0
        uu = 0.0
        for i in range(e.shape[0]):
            eu += e[i] * u[i]
            uu += u[i] * u[i]
        xs = eu / max(uu, tiny) if (eu > 0.0 and uu > tiny) else 0.0
        if h < 0.0:
            return min(scale, xs)
        vv = 0.0
        if joint:
            for j in range(d.shape[0]):
                vv += d[j] * d[j]
        else:
            vv = uu
        length = np.sqrt(vv)
        return min(h / max(length, tiny) if length > tiny else 0.0, xs)

    @nb.njit(cache=True, inline="always")
    def rotation_residual(goal, x, e):
        """e[3:6] = the rotation vector of R(goal[3:7]) R(x[3:7])^T:
        :func:`jacobian_ik.models.robot.rotation_error`'s arithmetic and sign rule."""
        w1, a1, b1, c1 = goal[3], goal[4], goal[5], goal[6]
        w2, a2, b2, c2 = x[3], -x[4], -x[5], -x[6]
        w = w1 * w2 - (a1 * a2 + b1 * b2 + c1 * c2)
        v0 = w1 * a2 + w2 * a1 + (b1 * c2 - c1 * b2)
        v1 = w1 * b2 + w2 * b1 + (c1 * a2 - a1 * c2)
        v2 = w1 * c2 + w2 * c1 + (a1 * b2 - b1 * a2)
        first = v0 if v0 != 0.0 else (v1 if v1 != 0.0 else v2)
        if w < 0.0 or (w == 0.0 and first < 0.0):
            v0, v1, v2 = -v0, -v1, -v2
        w = abs(w)
        s = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        angle = 2.0 * np.arctan2(s, w)
        scale = angle / max(s, 1e-300) if s > 1e-12 else 2.0 / max(w, 1e-300)
        e[3], e[4], e[5] = scale * v0, scale * v1, scale * v2
