"""Compiled (numba) arithmetic of the method selector: :class:`SelectCore`'s evaluate and step.

One call does, for ``N`` tasks, what :class:`jacobian_ik.envs.SelectCore` does in numpy: apply
the chosen method's step (``q += xi_a d_a``, limits clipped, a joint motion beyond ``MAX_ABS``
not taken), evaluate ``k(q)``, ``J``, ``e``, ``M = J J^T`` and every method's limited direction
``d``, predicted motion ``u`` and coefficient ``xi``, and write the observation blocks that need
no logarithm. The numpy core stays the reference (``engine="numpy"``); the tests require both to
agree bit for bit over long rollouts. That is possible because the reference sums every product
in index order (:func:`jacobian_ik.solvers.direction.gram`, ``matvec``, ``dot``), exactly as the
loops here, and because the logarithms (``log_error``, ``log_trace``, the progress) are taken by
numpy for both engines (numba's ``log`` differs from numpy's in the last bit).

Methods: the transpose and mLM (the paper's pair and the default action set), with any step rule
(task or joint bound, or the full step). Other action sets, the MuJoCo backend and robots without
compiled kinematics run the numpy core.

The two drivers are compiled without numba's reference counting (``_nrt=False``, a flag of the
pinned numba): with it, every array value bound inside the task loop (row views, the constant
arrays of ``consts``, the helpers' arguments after inlining) cost a call into numba's runtime,
about 75 % of the time (measured: 1.38 us per PUMA task with it, 0.35 us without). Nothing here
allocates therefore; the work buffers are :class:`SelectKernel`'s, so one kernel must not step
from two threads at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..models import MAX_ABS, Robot
from ..models.compiled import AVAILABLE, kernel_spec, nb
from ..solvers.methods import SINGULAR_RTOL, TINY_TRACE
from ..solvers.rules import LOCK_PUSH_RTOL, TINY

__all__ = ["AVAILABLE", "KERNEL_METHODS", "SelectKernel"]

#: The methods the kernel runs, by code (their index here).
KERNEL_METHODS = ("transpose", "mlm")

if nb is not None:
    from numba import types

    from ..models.compiled import FKJ_ADDRESS, address, as_fkj, fk_rows

    def _ro(dtype: types.Type) -> types.Array:
        return types.Array(dtype, 1, "C", readonly=True)

    _F, _B, _I = types.float64, types.boolean, types.int64
    #: Numba type of :attr:`SelectKernel.consts`: kinematics, limits, angular rows, the joints
    #: the observation encodes, the method codes, the offdiagonal index pairs, the observation
    #: slots and the rules (flat: a parallel loop cannot take a nested tuple).
    _CONSTS = types.Tuple(
        (
            *FKJ_ADDRESS,
            _F[::1],
            *(_ro(_F), _ro(_F), _ro(_B), _ro(_B)),
            *(_ro(_I),) * 6,
            *(_F, _B, _F, _F, _F, _F, _F),
        )
    )
    _STATE = (_F[:, ::1], _F[:, ::1], _F[:, ::1], _F[:, ::1], _F[::1], _F[:, :, ::1])
    _CANDIDATES = (_F[:, :, ::1], _F[:, :, ::1], _F[:, ::1], _F[:, ::1])
    _WORK = types.Tuple((_F[:, ::1], _F[:, ::1], _F[:, ::1], _F[::1], _F[::1]))

    @nb.njit(cache=True, inline="always")
    def _gram(J, M):
        m, n = J.shape
        for i in range(m):
            for k in range(m):
                s = J[i, 0] * J[k, 0]
                for j in range(1, n):
                    s += J[i, j] * J[k, j]
                M[i, k] = s

    @nb.njit(cache=True, inline="always")
    def _row_sum(v):
        s = v[0]
        for i in range(1, v.shape[0]):
            s += v[i]
        return s

    @nb.njit(cache=True, inline="always")
    def _dot(a, b):
        s = a[0] * b[0]
        for i in range(1, a.shape[0]):
            s += a[i] * b[i]
        return s

    @nb.njit(cache=True, inline="always")
    def _method(code, J, e, M, tr, d, u, be, rtol, tiny_trace):
        """``d = J^T B e`` and ``u = M B e`` of the transpose (0) or mLM (1); ok flag.

        ``tr`` is ``tr M``. As the numpy methods: where B is undefined it is zero (d = u = 0).
        """
        m, n = J.shape
        ok = True
        for i in range(m):
            be[i] = e[i]
        if code == 1:
            for i in range(m):
                ok = ok and M[i, i] > rtol * tr and tr > tiny_trace
            for i in range(m):
                be[i] = (1.0 / M[i, i]) * e[i] if ok else 0.0
        for j in range(n):
            s = J[0, j] * be[0]
            for i in range(1, m):
                s += J[i, j] * be[i]
            d[j] = s
        for i in range(m):
            s = M[i, 0] * be[0]
            for k in range(1, m):
                s += M[i, k] * be[k]
            u[i] = s
        return ok

    @nb.njit(cache=True, inline="always")
    def _trace(M):
        s = M[0, 0]
        for i in range(1, M.shape[0]):
            s += M[i, i]
        return s

    @nb.njit(cache=True, inline="always")
    def _lock(consts, q, J, d, Jb):
        """Jb = J with the columns of the joints at a limit that d pushes out zeroed (numpy's
        active set, :func:`jacobian_ik.solvers.limited_direction`); True if any was."""
        lower, upper, limited = consts[3:6]
        lock_atol, push_rtol = consts[15:17]
        m, n = J.shape
        push = 0.0
        for j in range(n):
            push = max(push, abs(d[j]))
        push *= push_rtol
        blocked = False
        for j in range(n):
            lock = limited[j] and (
                (q[j] <= lower[j] + lock_atol and d[j] < -push)
                or (q[j] >= upper[j] - lock_atol and d[j] > push)
            )
            if lock and not blocked:  # the first lock: start Jb as a copy of J
                for jj in range(n):
                    for i in range(m):
                        Jb[i, jj] = J[i, jj]
            if lock:
                for i in range(m):
                    Jb[i, j] = 0.0
            blocked = blocked or lock
        return blocked

    @nb.njit(cache=True, inline="always")
    def _limited(consts, code, q, J, e, M, d, u, Jb, Mb, be):
        """The method's direction with the joints at a limit locked (numpy's
        :func:`jacobian_ik.solvers.limited_direction`); returns (ok, tr of the M used)."""
        rtol, tiny_trace = consts[17:19]
        m = J.shape[0]
        tr = _trace(M)
        ok = _method(code, J, e, M, tr, d, u, be, rtol, tiny_trace)
        if not _lock(consts, q, J, d, Jb):
            return ok, tr
        _gram(Jb, Mb)
        tr = _trace(Mb)
        ok = _method(code, Jb, e, Mb, tr, d, u, be, rtol, tiny_trace)
        free, zero = 0, False
        for i in range(m):
            free += Mb[i, i] != 0.0
            zero = zero or Mb[i, i] == 0.0
        if ok or not zero:
            return ok, tr
        fill = tr / max(free, 1)  # drop the rows the locks leave without joints (as numpy)
        for i in range(m):
            if Mb[i, i] == 0.0:
                Mb[i, i] = fill
        ok = _method(code, Jb, e, Mb, _trace(Mb), d, u, be, rtol, tiny_trace)
        _gram(Jb, Mb)  # u = M B e with the true (unfilled) M: zero on the dropped rows
        for i in range(m):
            s = Mb[i, 0] * be[0]
            for k in range(1, m):
                s += Mb[i, k] * be[k]
            u[i] = s
        return ok, _trace(Mb)

    @nb.njit(cache=True, inline="always")
    def _coefficient(e, d, u, code, tr, h, joint, tiny, tiny_trace):
        """xi of :func:`jacobian_ik.solvers.step_coefficient` (``h < 0``: the full step)."""
        eu, uu = _dot(e, u), _dot(u, u)
        xs = eu / max(uu, tiny) if (eu > 0.0 and uu > tiny) else 0.0
        if h < 0.0:
            scale = 1.0
            if code == 0:
                scale = 1.0 / tr if tr > tiny_trace else 0.0
            return min(scale, xs)
        length = np.sqrt(_dot(d, d)) if joint else np.sqrt(_dot(u, u))
        bound = h / max(length, tiny) if length > tiny else 0.0
        return min(bound, xs)

    @nb.njit(cache=True, inline="always")
    def _evaluate(consts, t, q, goal, x, e, dist, M, D, U, XI, obs, work):
        """Kinematics, candidates and observation blocks of task t (the numpy ``_evaluate``)."""
        fk_c, fk_jit, par = consts[:3]
        angular, codes = consts[6], consts[9]
        h, joint = consts[13:15]
        tiny_trace, tiny = consts[18:20]
        fkj = as_fkj((fk_c, fk_jit))
        m, k = goal.shape[1], codes.shape[0]
        J, Jb, Mb, be, rem = work
        qt, xt, et, Mt, gt = q[t], x[t], e[t], M[t], goal[t]
        fkj(par, qt, xt, J)
        two_pi = 2.0 * np.pi
        for i in range(m):
            v = gt[i] - xt[i]
            et[i] = ((v + np.pi) % two_pi) - np.pi if angular[i] else v
        dt = np.sqrt(_dot(et, et))
        dist[t] = dt
        _gram(J, Mt)
        Dt, Ut, XIt = D[t], U[t], XI[t]
        for c in range(k):
            dc, uc = Dt[c], Ut[c]
            ok, tr = _limited(consts, codes[c], qt, J, et, Mt, dc, uc, Jb, Mb, be)
            xi = _coefficient(et, dc, uc, codes[c], tr, h, joint, tiny, tiny_trace)
            XIt[c] = xi if ok else 0.0
        _blocks(consts, qt, et, dt, Mt, Ut, XIt, obs[t], rem)

    @nb.njit(cache=True, inline="always")
    def _blocks(consts, q, e, dist, M, U, XI, obs, rem):
        """The observation blocks of one task without a logarithm, as float64 (see
        :class:`SelectLayout`); every argument is that task's row."""
        _, _, _, lower, upper, _, _, rev, lim, _, iu0, iu1, slots = consts[:13]
        m, k = e.shape[0], U.shape[0]
        d0 = max(dist, 1e-300)
        s_dir, s_diag, s_off, s_cos, s_rem, s_up, s_c, s_s, s_l = slots[:9]
        for i in range(m):
            obs[s_dir + i] = e[i] / d0
        trs = max(_trace(M), 1e-300)
        for i in range(m):
            obs[s_diag + i] = M[i, i] / trs
        for p in range(iu0.shape[0]):
            obs[s_off + p] = M[iu0[p], iu1[p]] / trs
        for c in range(k):
            uc = U[c]
            eu = _dot(e, uc)
            un = np.sqrt(_dot(uc, uc))
            obs[s_cos + c] = eu / max(un * d0, 1e-300) if un > 1e-300 else 0.0
            for i in range(m):
                rem[i] = e[i] - XI[c] * uc[i]
            obs[s_rem + c] = np.sqrt(_dot(rem, rem)) / d0
            obs[s_up + c] = 1.0 if eu <= 0.0 else 0.0
        for p in range(rev.shape[0]):
            obs[s_c + p] = np.cos(q[rev[p]])
            obs[s_s + p] = np.sin(q[rev[p]])
        for p in range(lim.shape[0]):
            j = lim[p]
            obs[s_l + p] = 2.0 * (q[j] - lower[j]) / (upper[j] - lower[j]) - 1.0

    @nb.njit((_CONSTS, types.int64[::1], *_STATE, *_CANDIDATES, _WORK), cache=True, _nrt=False)
    def _evaluate_rows(consts, rows, q, goal, x, e, dist, M, D, U, XI, obs, work):
        for r in range(rows.shape[0]):
            _evaluate(consts, rows[r], q, goal, x, e, dist, M, D, U, XI, obs, work)

    @nb.njit(
        (_CONSTS, types.int64[::1], _B[::1], *_STATE, *_CANDIDATES, _B[::1], _WORK, _F[::1]),
        cache=True,
        _nrt=False,
    )
    def _step(consts, actions, active, q, goal, x, e, dist, M, D, U, XI, obs, uphill, work, qn):
        """Apply ``actions`` where ``active``, then evaluate every task (numpy's ``step``)."""
        lower, upper, limited = consts[3:6]
        n = q.shape[1]
        for t in range(q.shape[0]):
            a = actions[t]
            qt, Dta = q[t], D[t, a]
            uphill[t] = _dot(e[t], U[t, a]) <= 0.0
            xi = XI[t, a] if active[t] else 0.0
            wild = False
            for j in range(n):
                v = qt[j] + (xi * Dta[j] if active[t] else 0.0)
                if limited[j]:
                    v = min(max(v, lower[j]), upper[j])
                qn[j] = v
                wild = wild or not abs(v) <= MAX_ABS
            if not wild:
                for j in range(n):
                    qt[j] = qn[j]
            _evaluate(consts, t, q, goal, x, e, dist, M, D, U, XI, obs, work)


def supported(robot: Robot, methods: tuple[str, ...]) -> list[str]:
    """What keeps the kernel from running this selector (empty if nothing)."""
    found = []
    if not AVAILABLE:
        found.append("numba is not installed")
    elif kernel_spec(robot) is None:
        found.append(f"backend {robot.backend!r} (no compiled kinematics)")
    elif robot.pose:
        found.append("a pose task (the kernel's task error is the raw difference)")
    unknown = [name for name in methods if name not in KERNEL_METHODS]
    if unknown:
        found.append(f"methods {unknown} (the kernel runs {', '.join(KERNEL_METHODS)})")
    return found


class SelectKernel:
    """The compiled arithmetic for one selector's robot, action set, step rule and layout.

    Args:
        robot: Kinematics with compiled ``fkj`` (:func:`supported` is empty).
        methods: The action set (a subset of :data:`KERNEL_METHODS`).
        step: Bound ``h`` or None (full step).
        step_space: ``"task"`` or ``"joint"``.
        layout: The selector's :class:`jacobian_ik.envs.SelectLayout`.
        lock_atol: The active set's distance to a limit.
    """

    def __init__(
        self,
        robot: Robot,
        methods: tuple[str, ...],
        step: float | None,
        step_space: str,
        layout: Any,
        lock_atol: float,
    ) -> None:
        spec = kernel_spec(robot)
        assert spec is not None and not supported(robot, methods)
        fkj, par = spec
        self.m = m = int(robot.m)
        n = int(robot.n)
        #: Work buffers of one task's evaluation (J, J locked, M locked, B e, the remainder)
        #: and of a step (the new q): allocated once, so that the kernels run without NRT.
        self._work = (
            np.empty((m, n)),
            np.empty((m, n)),
            np.empty((m, m)),
            np.empty(m),
            np.empty(m),
        )
        self._buffers = (self._work, np.empty(n))
        slots = [
            layout.slices[name].start
            for name in (
                *("direction", "diag", "offdiag", "cosine", "remaining", "uphill"),
                *("cos", "sin", "limited"),
            )
        ]

        def ints(values: Any) -> np.ndarray:
            return np.ascontiguousarray(values, dtype=np.int64)

        #: The kernels' constant arguments (see ``_CONSTS``).
        self.consts = (
            *address(fkj),
            par,
            *(np.ascontiguousarray(a) for a in (robot.lower, robot.upper)),
            np.ascontiguousarray(robot.limited),
            np.ascontiguousarray(robot.angular_task),
            ints(layout.rev),
            ints(layout.lim),
            ints([KERNEL_METHODS.index(name) for name in methods]),
            ints(layout.iu[0]),
            ints(layout.iu[1]),
            ints(slots),
            -1.0 if step is None else float(step),
            step_space == "joint",
            float(lock_atol),
            float(LOCK_PUSH_RTOL),
            float(SINGULAR_RTOL),
            float(TINY_TRACE),
            float(TINY),
        )

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Compiled ``k(q)`` for ``q (..., n)`` (the resets' goal sampling; equal to the numpy
        kinematics bit for bit, as the tests check)."""
        q = np.asarray(q, dtype=float)
        flat = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
        return fk_rows(self.consts[:2], self.consts[2], flat, self.m).reshape(*q.shape[:-1], self.m)

    def evaluate(self, rows: np.ndarray, state: tuple, candidates: tuple) -> None:
        """Evaluate tasks ``rows`` in place (``state`` = q, goal, x, e, dist, M;
        ``candidates`` = d, u, xi, blocks)."""
        rows = np.ascontiguousarray(rows, np.int64)
        _evaluate_rows(self.consts, rows, *state, *candidates, self._work)

    def step(
        self, actions: np.ndarray, active: np.ndarray, state: tuple, candidates: tuple
    ) -> np.ndarray:
        """Step and evaluate every task in place; returns ``predicted_ascent`` of the actions."""
        uphill = np.empty(actions.shape[0], dtype=bool)
        _step(self.consts, actions, active, *state, *candidates, uphill, *self._buffers)
        return uphill
